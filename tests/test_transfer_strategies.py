"""Initial-population strategies (trgo_jax.transfer.initial_population): exact counts, shapes,
POP_S handling and the transfer benefit on the shifted-ZDT1 problem (known answer)."""

import jax
import numpy as np
import pytest

from trgo_jax.moea import hypervolume, non_dominated_rank
from trgo_jax.transfer import InitialPopulation, best_by_nds, initial_population
from trgo_jax.transfer.analytic import ShiftedZDT1, shifted_zdt1

D, M, N, DIM = 6, 16, 40, 8
ES = dict(population_size=6, generations=15, std_init=0.2)
REF = np.array([1.1, 6.0])
CASES = [("random", "es"), ("platdata", "es"), ("trgo", "nearest"), ("trgo", "surrogate"), ("trgo", "es")]


def uniform(key, n):
    return np.asarray(jax.random.uniform(key, (n, D)), np.float64)


@pytest.fixture(scope="module")
def source():
    """A source population of 2M: the optimal set on the source plus M dominated gaits."""
    src = ShiftedZDT1(0.1, n_var=D)
    X = np.vstack([src.optimal_set(np.linspace(0.0, 1.0, M)), uniform(jax.random.key(11), M)])
    F, _ = src(X)
    return X, F


def run(strategy, solver, seed, source):
    ev = ShiftedZDT1(0.5, n_var=D)
    opts = {"es": ES, "surrogate": dict(steps=30), "nearest": None}[solver]
    P = initial_population(strategy, jax.random.key(seed), ev, N, X_source=source[0], F_source=source[1],
                           n_source=M, sample_fn=uniform, solver=solver, solver_options=opts, dim=DIM)
    return ev, P


@pytest.fixture(scope="module")
def runs(source):
    return {(s, v, seed): run(s, v, seed, source) for s, v in CASES for seed in (0, 1, 2)}


@pytest.mark.parametrize("strategy,solver", CASES)
def test_exactly_n_evaluated_individuals_and_exact_counts(runs, strategy, solver):
    for seed in (0, 1, 2):
        ev, P = runs[(strategy, solver, seed)]
        assert isinstance(P, InitialPopulation)
        assert P.X.shape == (N, D) and P.F.shape == (N, 2)
        assert np.all((P.X >= 0) & (P.X <= 1)) and np.all(np.isfinite(P.F))
        F, met = shifted_zdt1(P.X, 0.5)  # every reported objective belongs to its gait on the target
        np.testing.assert_allclose(P.F, F)
        np.testing.assert_array_equal(P.metrics["fell"], met["fell"])
        assert all(v.shape == (N,) for v in P.metrics.values())
        assert P.n_evals == ev.n_evals == sum(P.breakdown.values())  # every simulation counted
        assert P.wall_s > 0
    expected = {"random": N, "platdata": N, "nearest": (N - M) + M, "surrogate": (N - M) + M,
                "es": (N - M) + M * ES["population_size"] * ES["generations"]}
    assert ev.n_evals == expected[strategy if strategy != "trgo" else solver]


def test_platdata_is_pop_s_reevaluated_plus_random(runs, source):
    X, F = source
    _, P = runs[("platdata", "es", 0)]
    pop_s = X[:M]  # the optimal set: exactly the first front of the source population
    assert np.all(np.asarray(non_dominated_rank(F))[:M] == 0)
    assert {tuple(r) for r in P.X[:M]} == {tuple(r) for r in pop_s}
    assert P.breakdown == {"source_reeval": M, "target_samples": N - M}
    np.testing.assert_allclose(P.F[:M], shifted_zdt1(P.X[:M], 0.5)[0])  # target, not source values


def test_trgo_population_is_transferred_points_plus_best_samples(runs):
    _, P = runs[("trgo", "es", 0)]
    res = P.info["gigp"]
    np.testing.assert_array_equal(P.X[:M], res.X)
    # the rest are the evaluated target samples (all of them here: n_target_samples = N - M)
    assert {tuple(r) for r in P.X[M:]} == {tuple(r) for r in res.X_target}
    _, Pn = runs[("trgo", "nearest", 0)]
    assert len({tuple(r) for r in Pn.X}) == N  # nearest's picks are not duplicated by the fill
    assert Pn.breakdown["fill"] == M


def test_trgo_beats_random_hypervolume_on_moving_optimal_set(runs):
    """The source front is attainable on the target, but at other gaits: Tr-GO finds gaits whose
    target objectives match the source's in latent space, random sampling does not."""
    hv = {(s, v, seed): float(hypervolume(P.F, REF)) for (s, v, seed), (_, P) in runs.items()}
    for seed in (0, 1, 2):
        assert hv[("trgo", "es", seed)] > hv[("random", "es", seed)] + 0.2
    med = lambda s, v: np.median([hv[(s, v, seed)] for seed in (0, 1, 2)])
    assert med("trgo", "surrogate") > med("random", "es")
    # the transferred gaits approach the target's optimal set x_i = 0.5 from the source's 0.1
    _, P = runs[("trgo", "es", 0)]
    assert np.mean(np.abs(P.X[:M, 1:] - 0.5)) < 0.5 * np.mean(np.abs(P.X[:M, 1:] * 0 + 0.1 - 0.5))


def test_pop_s_is_the_best_by_non_dominated_sorting(source):
    X, F = source
    idx = best_by_nds(F, M)
    assert sorted(idx.tolist()) == list(range(M))
    assert len(best_by_nds(F, 3)) == 3 and set(best_by_nds(F, 3).tolist()) <= set(range(M))


def test_default_sampler_is_the_gait_sampler():
    from trgo_jax import gait

    ev = ShiftedZDT1(0.5, n_var=gait.N_PARAMS)
    P = initial_population("random", jax.random.key(0), ev, 8)
    # tripod-template sampling, not uniform: amplitudes and offsets stay near the template
    dev = np.abs(P.X - gait.tripod())[:, np.r_[0:18, 36:54]]
    assert dev.mean() < 0.2
    assert P.X.shape == (8, gait.N_PARAMS) and ev.n_evals == P.n_evals == 8


def test_bad_input_errors(source):
    X, F = source
    ev = ShiftedZDT1(0.5, n_var=D)
    key = jax.random.key(0)
    with pytest.raises(ValueError, match="unknown strategy"):
        initial_population("transfer", key, ev, N, sample_fn=uniform)
    with pytest.raises(ValueError, match="needs X_source and F_source"):
        initial_population("trgo", key, ev, N, sample_fn=uniform)
    with pytest.raises(ValueError, match="at least one target sample"):
        initial_population("trgo", key, ev, M, X_source=X, F_source=F, n_source=M, sample_fn=uniform)
    with pytest.raises(ValueError, match="sample_fn returns"):
        initial_population("platdata", key, ev, N, X_source=X, F_source=F, sample_fn=lambda k, n: uniform(k, n)[:, :3])
    with pytest.raises(ValueError, match="objective dimension mismatch"):
        initial_population("platdata", key, ev, N, X_source=X, F_source=np.hstack([F, F]), sample_fn=uniform)
    with pytest.raises(ValueError, match="positive integer"):
        initial_population("random", key, ev, 0, sample_fn=uniform)


def test_nearest_with_fewer_kept_samples_than_source_points_keeps_n_distinct(source):
    def mostly_fallen(key, n):  # the first 12 of the N - M = 24 samples fall (x_2 > 0.97)
        X = uniform(key, n)
        X[:12, 1] = 0.99
        return X

    ev = ShiftedZDT1(0.5, n_var=D)
    P = initial_population("trgo", jax.random.key(5), ev, N, X_source=source[0], F_source=source[1], n_source=M,
                           sample_fn=mostly_fallen, solver="nearest", dim=DIM)
    res = P.info["gigp"]
    assert res.kept.sum() < M and not res.kept[:12].any()
    idx = res.sample_index
    assert len(idx) == M and len(set(idx.tolist())) < M  # repeats were chosen ...
    assert len({tuple(r) for r in P.X}) == N  # ... but the population holds each gait once
    # all N - M samples are in the population (picked or filled in), fresh samples make up the rest
    assert {tuple(r) for r in res.X_target} <= {tuple(r) for r in P.X} and P.breakdown["fill"] == M
    assert P.n_evals == ev.n_evals == (N - M) + P.breakdown["fill"]


def test_best_by_nds_with_a_mask_takes_whole_fronts_of_the_valid_rows():
    rng = np.random.default_rng(0)
    F = rng.random((N - M, 2))  # the fill's shape: compiled once already
    valid = rng.random(N - M) > 0.4
    sub = np.flatnonzero(valid)
    # brute-force Pareto ranks of the valid rows
    rank = np.full(len(F), -1)
    left, r = set(sub.tolist()), 0
    while left:
        front = {i for i in left if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in left)}
        for i in front:
            rank[i] = r
        left -= front
        r += 1
    for k in (1, 5, len(sub)):
        pick = best_by_nds(F, k, valid=valid)
        assert len(pick) == k and valid[pick].all()
        rest = np.setdiff1d(sub, pick)
        if len(rest):
            assert rank[pick].max() <= rank[rest].min()
    assert len(best_by_nds(F, 100, valid=valid)) == valid.sum()
