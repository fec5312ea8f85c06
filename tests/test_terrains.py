"""Terrains: determinism, Webots octave meaning (spectrum), rocks, MuJoCo hfield orientation, errors."""

import mujoco
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from trgo_jax import terrain_config as TC
from trgo_jax import terrains as T

EXPECTED = {"E0", "E1", "E2", "E3", "E1_oct6", "E1_oct8", "E1_oct11", "E3_oct6", "E3_oct8",
            "E3_oct11", "E2_h0.6", "E2_h0.8", "E2_h1.0"}

_w = np.hanning(T.GRID)
_WIN = np.outer(_w, _w)
_k = np.fft.fftfreq(T.GRID, 1.0 / T.GRID)
_K = np.hypot(*np.meshgrid(_k, _k))  # wavenumber in cycles across the field


def band_power(h, lo, hi):
    """Power of the Hann-windowed field at wavenumbers in [lo, hi) cycles across the field."""
    P = np.abs(np.fft.fft2((h - h.mean()) * _WIN)) ** 2
    return P[(_K >= lo) & (_K < hi)].sum()


def write(tmp_path, cfg, name="t.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_named_terrains_share_one_grid_and_start_at_zero():
    assert EXPECTED <= set(T.available())
    for name in EXPECTED:
        t = T.load(name)
        assert t.name == name
        assert t.heights.shape == (T.GRID, T.GRID) and t.heights.dtype == np.float32
        assert t.half_size == TC.HALF_SIZE
        assert t.heights.min() == 0.0 and np.isfinite(t.heights).all()
        assert t.max_height >= T.MIN_HFIELD_HEIGHT
        assert t.max_height == pytest.approx(max(t.heights.max(), T.MIN_HFIELD_HEIGHT))
        # The start point lies between the four central nodes: their mean.
        assert t.start_height == pytest.approx(float(t.heights[63:65, 63:65].mean()), abs=1e-6)
        assert not t.heights.flags.writeable
    assert T.load("E0").max_height == T.MIN_HFIELD_HEIGHT
    # hills: amplitude x the fractal sum, not re-normalised (Webots); more octaves, more relief
    f = T.fbm(3, 1)
    np.testing.assert_allclose(T.load("E1").heights, 0.4 * (f - f.min()), atol=1e-6)
    assert T.load("E1_oct6").max_height > T.load("E1").max_height


def test_deterministic_and_seeded(tmp_path):
    cfg = {"seed": 5, "hills": {"octaves": 4, "amplitude": 0.3},
           "rocks": {"height": 0.5, "count": 50}}
    a = T.load(write(tmp_path, cfg, "a.yaml"))
    b = T.load(write(tmp_path, cfg, "b.yaml"))  # another file: no cache hit
    assert a is not b and np.array_equal(a.heights, b.heights)
    assert T.load(tmp_path / "a.yaml") is a  # cached on the resolved path
    c = T.load(write(tmp_path, {**cfg, "seed": 6}, "c.yaml"))
    assert np.abs(a.heights - c.heights).max() > 0.05
    # The shipped E1 from a fresh generation equals the cached one.
    assert np.array_equal(T.generate(T.load("E1").config), T.load("E1").heights)


def test_octaves_follow_webots_feature_scale():
    # Octave o has 2^o lattice cells across the field: its energy sits below 2^o cycles.
    for seed in (1, 3):
        f3, f5 = T.fbm(3, seed), T.fbm(5, seed)
        # 5 octaves carry features 8-16 cycles across; 3 octaves (finest lattice 8 cells) don't.
        assert band_power(f5, 8, 16) > 50 * band_power(f3, 8, 16)
        assert band_power(f3, 8, 65) < 1e-4 * band_power(f3, 0, 65)
        # Both share the large scales (the first 3 octaves are the same draws).
        assert band_power(f5, 0, 4) == pytest.approx(band_power(f3, 0, 4), rel=0.05)
        # Each octave is zero on its lattice points; the field corners are on every lattice.
        assert np.abs(f5[[0, 0, -1, -1], [0, -1, 0, -1]]).max() < 1e-12


def test_octaves_finer_than_grid_saturate():
    # 6 -> 8 octaves adds grid-scale roughness (32-64 cycles across) ...
    e6, e8, e11 = (band_power(T.load(f"E1_oct{o}").heights, 32, 65) for o in (6, 8, 11))
    assert e8 > 3 * e6
    # ... while octaves 8-10 (256-1024 cells) are finer than the 127-cell grid: aliased and
    # at most sum_{o=8}^{10} 0.5^o of octave 0 in amplitude.
    assert e8 <= e11 < 1.2 * e8
    d = np.abs(T.fbm(11, 1) - T.fbm(8, 1)).max()
    assert 0 < d < sum(0.5 ** o for o in range(8, 11))


def test_rocks_heights_footprints_and_clear_zone():
    for name, h in (("E2", 0.5), ("E2_h0.6", 0.6), ("E2_h1.0", 1.0)):
        t = T.load(name)
        r = t.config["rocks"]
        hmax = h * TC.ROCK_HEIGHT_SCALE
        assert r["height"] == h and r["height_scale"] == TC.ROCK_HEIGHT_SCALE
        assert 0.9 * hmax < t.heights.max() <= hmax + 1e-6
        g = np.linspace(-t.half_size, t.half_size, T.GRID)
        X, Y = np.meshgrid(g, g)
        assert t.heights[np.hypot(X, Y) < r["clear_radius"]].max() == 0.0
        assert t.start_height == 0.0
        assert 0.2 < np.mean(t.heights > 0) < 0.5  # rocks with flat ground between
        rocks = T.place_rocks(np.random.default_rng([t.config["seed"], 1]), r["count"],
                              r["radius"], hmax, r["clear_radius"], t.half_size)
        assert rocks.shape == (r["count"], 4)
        assert (rocks[:, 3] >= 0).all() and (rocks[:, 3] <= hmax).all()
        assert (rocks[:, 2] >= r["radius"][0]).all() and (rocks[:, 2] <= r["radius"][1]).all()
        assert (np.hypot(rocks[:, 0], rocks[:, 1]) >= r["clear_radius"] + rocks[:, 2]).all()
        # Baked field == the rocks' maximum, on flat ground.
        assert np.allclose(T.rock_field(rocks, t.half_size), t.heights, atol=1e-6)


def test_mujoco_hfield_orientation_matches_height_at(tmp_path):
    # One asymmetric bump at (+1.5, -1.0) plus E1 hills: a transposed or flipped layout fails.
    t = T.load("E1")
    h = np.array(t.heights, np.float64)
    g = np.linspace(-t.half_size, t.half_size, T.GRID)
    X, Y = np.meshgrid(g, g)
    h += 0.3 * np.exp(-((X - 1.5) ** 2 + (Y + 1.0) ** 2) / (2 * 0.2 ** 2))
    top = h.max()
    xml = f"""<mujoco><asset><hfield name="h" nrow="{T.GRID}" ncol="{T.GRID}"
      size="{t.half_size} {t.half_size} {top} 0.1"/></asset>
      <worldbody><geom type="hfield" hfield="h"/></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    m.hfield_data[:] = (h / top).ravel()  # row-major, as Terrain.heights
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    bumped = T.Terrain("bump", t.half_size, h, {})
    pts = np.vstack([[[1.5, -1.0], [-1.5, 1.0], [-1.0, 1.5]],
                     np.random.default_rng(0).uniform(-2.9, 2.9, (60, 2))])
    gid = np.zeros(1, np.int32)
    z = np.array([5.0 - mujoco.mj_ray(m, d, np.array([x, y, 5.0]), np.array([0, 0, -1.0]),
                                      None, 1, -1, gid) for x, y in pts])
    assert np.abs(z - bumped.height_at(pts[:, 0], pts[:, 1])).max() < 2e-3
    bump = z[:3] - t.height_at(pts[:3, 0], pts[:3, 1])  # bump seen by MuJoCo, above the hills
    assert bump[0] > 0.29 and np.abs(bump[1:]).max() < 0.01


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.5, 3.5), st.floats(-3.5, 3.5))
def test_height_at_is_bilinear_within_cell(x, y):
    t = T.load("E3")
    z = float(t.height_at(x, y))
    c = int(np.clip(np.floor((x + t.half_size) / t.cell), 0, T.GRID - 2))
    r = int(np.clip(np.floor((y + t.half_size) / t.cell), 0, T.GRID - 2))
    corners = t.heights[r:r + 2, c:c + 2].astype(np.float64)
    assert corners.min() - 1e-9 <= z <= corners.max() + 1e-9
    assert float(t.height_at(-t.half_size + c * t.cell, -t.half_size + r * t.cell)) == \
        pytest.approx(t.heights[r, c], abs=1e-6)


def test_unknown_name_lists_available():
    with pytest.raises(TC.TerrainConfigError, match=r"unknown terrain 'E9'.*E0.*E1.*E2"):
        T.load("E9")
    with pytest.raises(FileNotFoundError):
        T.load("/nonexistent/E1.yaml")


@pytest.mark.parametrize("cfg, field", [
    ({"hills": {"octaves": 13, "amplitude": 0.4}}, "hills.octaves"),
    ({"hills": {"octaves": 2.5, "amplitude": 0.4}}, "hills.octaves"),
    ({"hills": {"octaves": True, "amplitude": 0.4}}, "hills.octaves"),
    ({"hills": {"octaves": 3}}, "hills.amplitude"),
    ({"hills": {"octaves": 3, "amplitude": 0.0}}, "hills.amplitude"),
    ({"hills": {"octaves": 3, "amplitude": 5.0}}, "hills.amplitude"),
    ({"hills": {"octaves": 3, "height": 0.4}}, "hills.amplitude"),
    ({"hills": {"octaves": 3, "amplitude": 0.4, "persistence": 0.5}}, "hills.persistence"),
    ({"hills": {"octaves": 3, "amplitude": 0.9}, "rocks": {"height": 3.0}}, "hills.amplitude or rocks.height"),
    ({"rocks": {"height": 8.0}}, "rocks.height x rocks.height_scale"),
    ({"hills": [3, 0.4]}, "hills"),
    ({"rocks": {"height": -0.1}}, "rocks.height"),
    ({"rocks": {"height": "tall"}}, "rocks.height"),
    ({"rocks": {"height": 0.5, "height_scale": 0}}, "rocks.height_scale"),
    ({"rocks": {"height": 0.5, "count": -1}}, "rocks.count"),
    ({"rocks": {"height": 0.5, "radius": [0.2, 0.1]}}, "rocks.radius"),
    ({"rocks": {"height": 0.5, "radius": 0.1}}, "rocks.radius"),
    ({"rocks": {"height": 0.5, "clear_radius": 9.0}}, "rocks.clear_radius"),
    ({"seed": -1}, "seed"),
    ({"half_size": 0.1}, "half_size"),
    ({"octaves": 3}, "octaves"),
])
def test_bad_fields_are_named(tmp_path, cfg, field):
    with pytest.raises(TC.TerrainConfigError) as e:
        T.load(write(tmp_path, cfg))
    assert f"'{field}'" in str(e.value) or field in str(e.value).split("allowed")[0]
    assert isinstance(e.value, ValueError)


def test_malformed_yaml(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("hills: {octaves: 3\n")
    with pytest.raises(TC.TerrainConfigError, match="not valid YAML"):
        T.load(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(TC.TerrainConfigError, match="mapping"):
        T.load(p)


def test_terrain_from_an_array_and_from_a_mapping():
    g = np.linspace(-3.0, 3.0, T.GRID)
    h = 0.1 * np.sin(g)[None, :] * np.ones((T.GRID, 1)) + 0.5
    t = T.from_array(h, half_size=3.0, name="wave")
    assert t.name == "wave" and t.heights.min() == 0.0
    np.testing.assert_allclose(t.heights, h - h.min(), atol=1e-6)
    assert float(t.height_at(g[10], 0.0)) == pytest.approx(float(h[0, 10] - h.min()), abs=1e-6)
    with pytest.raises(TC.TerrainConfigError, match="shape"):
        T.from_array(np.zeros((10, 10)))
    with pytest.raises(TC.TerrainConfigError, match="model's heightfield"):
        T.from_array(np.linspace(0, 2, T.GRID)[None, :] * np.ones((T.GRID, 1)))
    same = T.from_config(T.load("E2").config, name="E2copy")
    np.testing.assert_array_equal(same.heights, T.load("E2").heights)
    with pytest.raises(TC.TerrainConfigError, match="mine.yaml: .*hills.octaves"):
        T.from_config({"hills": {"octaves": 0, "amplitude": 0.2}}, src="mine.yaml")


def test_a_terrains_repr_is_one_short_line():
    r = repr(T.load("E1"))
    assert r.startswith("Terrain(name='E1'") and "128 x 128" in r and "\n" not in r and len(r) < 120
