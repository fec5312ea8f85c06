"""Initial-population strategies (trgo_jax.transfer.initial_population): exact counts, shapes,
POP_S handling and the transfer benefit on the shifted-ZDT1 problem (known answer); the registry
beyond the paper's three (the baselines mutation and best_of_k, Tr-GO's named ablations): exact
budgets known beforehand, variants' fixed settings, the identity map. One module, so that the
compiled programs (TCA, es, sorting) are shared."""

import jax
import numpy as np
import pytest

from trgo_jax.moea import hypervolume, non_dominated_rank
from trgo_jax.transfer import (REGISTRY, STRATEGIES, IdentityMap, InitialPopulation, best_by_nds,
                               initial_population, resolve_strategy, simulation_budget)
from trgo_jax.transfer.analytic import ShiftedZDT1, shifted_zdt1
from trgo_jax.transfer.strategies import BASES, LEAN_ES

D, M, N, DIM = 6, 16, 40, 8
ES = dict(population_size=6, generations=15, std_init=0.2)
REF = np.array([1.1, 6.0])
CASES = [("random", "es"), ("platdata", "es"), ("trgo", "nearest"), ("trgo", "surrogate"), ("trgo", "es")]
TRANSFER = dict(solver="es", solver_options=ES, dim=DIM)  # the caller's settings for the registry's variants
NEW = ("mutation", "best_of_k", "trgo_lean", "trgo_surrogate", "trgo_nearest", "trgo_identity")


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
    from trgo_jax.robots import hexapod

    ev = ShiftedZDT1(0.5, n_var=hexapod.N_PARAMS)
    P = initial_population("random", jax.random.key(0), ev, 8)
    # tripod-template sampling, not uniform: amplitudes and offsets stay near the template
    dev = np.abs(P.X - hexapod.tripod())[:, np.r_[0:18, 36:54]]
    assert dev.mean() < 0.2
    assert P.X.shape == (8, hexapod.N_PARAMS) and ev.n_evals == P.n_evals == 8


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


@pytest.fixture(scope="module")
def variants(source):
    """Each new strategy run with the same caller settings as the es runs above; trgo_lean through
    the compiled es loop (the evaluator's ``fn``, counted by the evaluator itself)."""
    out = {}
    for name in NEW:
        ev = ShiftedZDT1(0.5, n_var=D, jittable=name == "trgo_lean")
        out[name] = ev, initial_population(name, jax.random.key(0), ev, N, X_source=source[0], F_source=source[1],
                                           n_source=M, sample_fn=uniform, **TRANSFER)
    return out


@pytest.mark.parametrize("name", NEW)
def test_n_evaluated_individuals_in_the_box_and_every_simulation_counted(variants, name):
    ev, P = variants[name]
    assert P.X.shape == (N, D) and P.F.shape == (N, 2)
    assert np.all((P.X >= 0) & (P.X <= 1)) and np.all(np.isfinite(P.F))
    F, met = shifted_zdt1(P.X, 0.5)  # every reported objective belongs to its gait on the target
    np.testing.assert_allclose(P.F, F, rtol=1e-5)  # float32 in the compiled loop
    np.testing.assert_array_equal(P.metrics["fell"], met["fell"])
    assert P.n_evals == ev.n_evals == sum(P.breakdown.values())
    assert P.breakdown == simulation_budget(name, N, M, **TRANSFER)  # the budget, known beforehand


def test_best_of_k_default_budget_is_trgos_measured_simulations(runs, variants):
    trgo = runs[("trgo", "es", 0)][1]  # the same settings as TRANSFER
    assert trgo.n_evals == (N - M) + M * ES["population_size"] * ES["generations"]
    assert variants["best_of_k"][1].n_evals == variants["best_of_k"][0].n_evals == trgo.n_evals


def test_best_of_k_keeps_the_best_n_of_its_samples():
    drawn = []

    def recording(key, n):
        drawn.append(uniform(key, n))
        return drawn[-1]

    ev = ShiftedZDT1(0.5, n_var=D)
    P = initial_population("best_of_k", jax.random.key(1), ev, N, sample_fn=recording, budget=200)
    assert P.n_evals == ev.n_evals == 200 and P.breakdown == {"target_samples": 200}
    X = drawn[0]
    F, _ = shifted_zdt1(X, 0.5)
    rank = np.asarray(non_dominated_rank(F))
    kept = np.array([np.flatnonzero((X == x).all(1))[0] for x in P.X])
    rest = np.setdiff1d(np.arange(200), kept)
    assert len(set(kept.tolist())) == N and rank[kept].max() <= rank[rest].min()
    with pytest.raises(ValueError, match="budget >= n"):
        initial_population("best_of_k", jax.random.key(1), ev, N, sample_fn=uniform, budget=N - 1)


def test_mutation_is_pop_s_plus_mutants_of_its_members(variants, source):
    _, P = variants["mutation"]
    pop_s = source[0][best_by_nds(source[1], M)]
    np.testing.assert_array_equal(P.X[:M], pop_s)  # POP_S re-evaluated on the target
    parents = pop_s[np.arange(N - M) % M]
    changed = P.X[M:] != parents
    assert changed.any(1).all()  # every mutant is a new gait ...
    assert changed.sum(1).mean() < 2.5  # ... a few variables away from its parent (1/D each)
    assert not {tuple(r) for r in P.X[M:]} & {tuple(r) for r in pop_s}


def test_variants_fixed_settings_win_over_the_callers(variants):
    # trgo_surrogate ran with solver="es" and es options: still one simulation per source point
    assert variants["trgo_surrogate"][1].breakdown["inner"] == M
    base, s = resolve_strategy("trgo_surrogate", M, **TRANSFER)
    assert (base, s["solver"], s["solver_options"], s["dim"]) == ("trgo", "surrogate", None, DIM)
    # trgo_lean keeps the caller's other es options (std_init) under its own budget
    _, s = resolve_strategy("trgo_lean", M, **TRANSFER)
    assert s["solver_options"] == {**ES, **LEAN_ES} and s["solver_options"]["std_init"] == 0.2
    assert variants["trgo_lean"][1].breakdown["inner"] == M * (4 * 2 + 1)
    _, s = resolve_strategy("trgo_lean", M, solver="surrogate", solver_options={"steps": 5})
    assert s["solver"] == "es" and s["solver_options"] == dict(LEAN_ES)  # the surrogate's are dropped
    # trgo_nearest samples 10 x POP_S whatever the caller asks
    _, s = resolve_strategy("trgo_nearest", M, n_target_samples=N - M, gamma=0.7)
    assert (s["solver"], s["n_target_samples"], s["gamma"]) == ("nearest", 10 * M, 0.7)
    assert variants["trgo_nearest"][1].breakdown == {"target_samples": 10 * M, "inner": 0, "fill": 0}
    _, s = resolve_strategy("trgo_identity", M, solver="nearest", mu=0.2)
    assert (s["map"], s["solver"], s["mu"]) == ("identity", "nearest", 0.2)


def test_trgo_identity_matches_scaled_objectives_without_tca(variants, source):
    res = variants["trgo_identity"][1].info["gigp"]
    assert isinstance(res.fit, IdentityMap) and res.fit.dim == 2
    Fs = source[1][best_by_nds(source[1], M)]
    pooled = np.vstack([Fs, res.F_target[res.kept]])
    scaled = lambda F: (F - pooled.mean(0)) / pooled.std(0)
    np.testing.assert_allclose(np.asarray(res.fit.transform(Fs)), scaled(Fs), rtol=1e-10)
    np.testing.assert_allclose(res.error, np.linalg.norm(scaled(res.F) - scaled(Fs), axis=1), rtol=1e-5)
    assert type(variants["trgo_lean"][1].info["gigp"].fit).__name__ == "TCA"


def test_registry_order_and_unknown_names():
    assert STRATEGIES[:3] == ("random", "platdata", "trgo") and set(NEW) <= set(STRATEGIES)
    assert all(spec.base in BASES and spec.about and "\n" not in spec.about for spec in REGISTRY.values())
    ev = ShiftedZDT1(0.5, n_var=D)
    for call in (lambda: initial_population("trgo_fast", jax.random.key(0), ev, N, sample_fn=uniform),
                 lambda: simulation_budget("trgo_fast", N)):
        with pytest.raises(ValueError, match="unknown strategy 'trgo_fast'") as err:
            call()
        assert all(name in str(err.value) for name in STRATEGIES)


def test_budgets_at_the_paper_sizes():
    total = {name: sum(simulation_budget(name, 200, 100).values()) for name in STRATEGIES}
    assert total == {"random": 200, "platdata": 200, "trgo": 8100, "mutation": 200, "best_of_k": 8100,
                     "trgo_lean": 1000, "trgo_surrogate": 200, "trgo_nearest": 1000, "trgo_identity": 8100}
    assert simulation_budget("best_of_k", 200, budget=500) == {"target_samples": 500}


def test_trgo_lean_never_returns_a_gait_worse_than_its_warm_start(variants, source):
    _, P = variants["trgo_lean"]
    res = P.info["gigp"]
    pop_s = best_by_nds(source[1], M)
    t = np.asarray(res.fit.transform(source[1][pop_s]))
    err0 = np.linalg.norm(np.asarray(res.fit.transform(shifted_zdt1(source[0][pop_s], 0.5)[0])) - t, axis=1)
    assert np.all(res.error <= err0 + 1e-4)  # the start is a candidate (float32 loop)
