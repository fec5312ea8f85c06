"""benchmarks.webots_octaves: the table lookups of Webots' Perlin terrain generator."""

from benchmarks.webots_octaves import TABLE, corners, fail_share, lookups


def test_corners_are_the_floor_and_the_next_lattice_point():
    # 4 points at octave 1: t = 0, 0.25, 0.5, 0.75 -> t * 2 floors to 0, 0, 1, 1; corners 0..2
    assert corners(4, 1).tolist() == [0, 1, 2]


def test_up_to_nine_octaves_fit_the_table_on_the_usual_grids():
    for dim in (50, 128):
        for octaves in (3, 5, 6, 8, 9):
            r = lookups(octaves, dim, dim)
            assert r["outer_max_worst"] <= TABLE and r["fail_share"] == 0.0, r


def test_eleven_octaves_read_past_the_table_for_every_seed():
    for dim in (50, 128):
        r = lookups(11, dim, dim)
        assert r["inner_max"] > TABLE and r["fails_always"] and r["fail_share"] == 1.0


def test_ten_octaves_fail_for_every_random_permutation_on_a_128_grid():
    # octave 9 reaches gy = 509: any permutation value above 3 among the visited entries fails
    assert lookups(10, 128, 128)["outer_max_best"] <= TABLE
    assert fail_share(10, 128, 128, n_perm=200) == 1.0
