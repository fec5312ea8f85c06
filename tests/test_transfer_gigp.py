"""Tr-GIGP (trgo_jax.transfer.tr_gigp) and its inner solvers on the shifted-ZDT1 transfer problem."""

import jax
import numpy as np
import pytest

from trgo_jax.transfer import GIGPConfig, IdentityMap, tr_gigp
from trgo_jax.transfer.analytic import ShiftedZDT1, shifted_zdt1

D, M, N_T, DIM = 6, 16, 24, 8
ES = dict(population_size=6, generations=5, std_init=0.2)


@pytest.fixture(scope="module")
def problem():
    src = ShiftedZDT1(0.1, n_var=D)
    Xs = src.optimal_set(np.linspace(0.0, 1.0, M))
    Fs, _ = src(Xs)
    Xt = np.asarray(jax.random.uniform(jax.random.key(7), (N_T, D)), np.float64)
    Ft, mt = shifted_zdt1(Xt, 0.5)
    return Xs, Fs, Xt, Ft, mt


@pytest.fixture(scope="module")
def es_runs(problem):
    """The same es search through the host loop and through the compiled loop."""
    Xs, Fs, Xt, _, _ = problem
    out = {}
    for jittable in (False, True):
        ev = ShiftedZDT1(0.5, n_var=D, jittable=jittable)
        res = tr_gigp(jax.random.key(3), ev, Xs, Fs, Xt, solver="es", solver_options=ES, dim=DIM)
        out[jittable] = (ev, res)
    return out


def test_outliers_dropped_before_tca(problem):
    Xs, Fs, Xt, Ft, mt = problem
    bad = (Xt[:, 1] > 0.97) | (Xt[:, 2] < 0.03)
    assert bad.any() and not bad.all()  # the fixture exercises both cases
    ev = ShiftedZDT1(0.5, n_var=D)
    res = tr_gigp(jax.random.key(0), ev, Xs, Fs, Xt, solver="nearest", dim=DIM)
    np.testing.assert_array_equal(res.kept, ~bad)
    assert res.fit.n_target == int((~bad).sum()) and res.fit.n_source == M
    assert ev.n_evals == N_T and res.n_evals == N_T and res.n_inner_evals == 0
    assert not (res.metrics["fell"] | res.metrics["reversed"]).any()


def test_nearest_is_an_optimal_distinct_assignment(problem):
    Xs, Fs, Xt, Ft, mt = problem
    ev = ShiftedZDT1(0.5, n_var=D)
    res = tr_gigp(jax.random.key(0), ev, Xs, Fs, Xt, F_target=Ft, metrics_target=mt, solver="nearest", dim=DIM)
    assert ev.n_evals == 0 and res.n_evals == 0  # given samples cost nothing here
    idx = res.sample_index
    assert len(set(idx.tolist())) == M and res.kept[idx].all()
    np.testing.assert_array_equal(res.X, Xt[idx])
    np.testing.assert_array_equal(res.F, Ft[idx])
    targets = np.asarray(res.fit.transform(Fs))
    lat = np.asarray(res.fit.transform(Ft))
    cost = ((targets[:, None] - lat[None]) ** 2).sum(-1)
    np.testing.assert_allclose(res.error, np.sqrt(cost[np.arange(M), idx]))
    total = cost[np.arange(M), idx].sum()
    # no swap of two assignments and no move to an unused kept sample lowers the total cost
    for i in range(M):
        for j in range(i + 1, M):
            swapped = total - cost[i, idx[i]] - cost[j, idx[j]] + cost[i, idx[j]] + cost[j, idx[i]]
            assert swapped >= total - 1e-9
        for u in set(np.flatnonzero(res.kept)) - set(idx.tolist()):
            assert cost[i, u] >= cost[i, idx[i]] - 1e-9


def test_es_host_loop_and_compiled_loop_agree_and_count_exactly(es_runs):
    budget = ES["population_size"] * ES["generations"]
    (ev_h, host), (ev_j, jit) = es_runs[False], es_runs[True]
    for ev, res in ((ev_h, host), (ev_j, jit)):
        assert ev.n_evals == N_T + M * budget  # counted by the evaluator itself
        assert res.n_evals == ev.n_evals and res.n_inner_evals == M * budget
        assert res.X.shape == (M, D) and np.all((res.X >= 0) & (res.X <= 1))
        F, _ = shifted_zdt1(res.X, 0.5)
        np.testing.assert_allclose(res.F, F, rtol=1e-5)  # reported objectives are the gaits'
    np.testing.assert_allclose(jit.X, host.X, atol=1e-5)
    np.testing.assert_allclose(jit.error, host.error, rtol=1e-3, atol=1e-5)


def test_es_reduces_latent_distance_from_the_warm_start(problem, es_runs):
    Xs, Fs, _, _, _ = problem
    _, res = es_runs[False]
    F0, _ = shifted_zdt1(Xs, 0.5)  # the source gaits as they do on the target
    t = np.asarray(res.fit.transform(Fs))
    err0 = np.sqrt(((np.asarray(res.fit.transform(F0)) - t) ** 2).sum(1))
    assert res.error.mean() < 0.7 * err0.mean()


def test_es_warm_start_is_evaluated_and_kept_when_the_search_does_not_beat_it(problem, es_runs):
    Xs, Fs, Xt, _, _ = problem
    ev = ShiftedZDT1(0.5, n_var=D)
    res = tr_gigp(jax.random.key(3), ev, Xs, Fs, Xt, solver="es", solver_options=dict(ES, evaluate_start=True),
                  dim=DIM)
    budget = ES["population_size"] * ES["generations"] + 1
    assert ev.n_evals == N_T + M * budget and res.n_inner_evals == M * budget
    # the same search as without the start (same key), with the start as one more candidate
    _, plain = es_runs[False]
    t = np.asarray(res.fit.transform(Fs))
    err0 = np.linalg.norm(np.asarray(res.fit.transform(shifted_zdt1(Xs, 0.5)[0])) - t, axis=1)
    np.testing.assert_allclose(res.error, np.minimum(plain.error, err0), rtol=1e-9)
    start = err0 < plain.error
    np.testing.assert_array_equal(res.X[start], Xs[start])
    np.testing.assert_array_equal(res.X[~start], plain.X[~start])


def test_identity_map_matches_the_scaled_objectives(problem):
    Xs, Fs, Xt, Ft, mt = problem
    res = tr_gigp(jax.random.key(0), ShiftedZDT1(0.5, n_var=D), Xs, Fs, Xt, F_target=Ft, metrics_target=mt,
                  solver="nearest", map="identity")
    assert isinstance(res.fit, IdentityMap) and res.fit.n_target == res.kept.sum()
    pooled = np.vstack([Fs, Ft[res.kept]])
    scaled = lambda F: (F - pooled.mean(0)) / pooled.std(0)
    np.testing.assert_allclose(np.asarray(res.fit.transform(Ft)), scaled(Ft), rtol=1e-10)
    # nearest in objective space: the latent error is the scaled objective distance
    np.testing.assert_allclose(res.error, np.linalg.norm(scaled(Ft[res.sample_index]) - scaled(Fs), axis=1))
    with pytest.raises(ValueError, match="unknown latent map 'pca'; allowed"):
        GIGPConfig(map="pca")
    with pytest.raises(ValueError, match="dim must be an integer >= 1"):
        GIGPConfig(dim=0)


def test_surrogate_one_true_evaluation_per_point(problem):
    Xs, Fs, Xt, _, _ = problem
    ev = ShiftedZDT1(0.5, n_var=D)
    res = tr_gigp(jax.random.key(0), ev, Xs, Fs, Xt, solver="surrogate", solver_options=dict(steps=30), dim=DIM)
    assert res.n_inner_evals == M and ev.n_evals == N_T + M
    assert np.all((res.X >= 0) & (res.X <= 1)) and np.all(np.isfinite(res.error))
    F, _ = shifted_zdt1(res.X, 0.5)
    np.testing.assert_allclose(res.F, F)


class ThreeObjectives(ShiftedZDT1):
    def __call__(self, X):
        F, met = super().__call__(X)
        return np.hstack([F, F[:, :1]]), met


class NaNObjectives(ShiftedZDT1):
    def __call__(self, X):
        F, met = super().__call__(X)
        F[0, 1] = np.nan
        return F, met


def test_bad_input_errors(problem):
    Xs, Fs, Xt, Ft, mt = problem
    ev = ShiftedZDT1(0.5, n_var=D)
    key = jax.random.key(0)
    all_bad = {"fell": np.ones(N_T, bool), "reversed": np.zeros(N_T, bool)}
    with pytest.raises(ValueError, match="all 24 target samples are outliers"):
        tr_gigp(key, ev, Xs, Fs, Xt, F_target=Ft, metrics_target=all_bad, solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="no target samples"):
        tr_gigp(key, ev, Xs, Fs, Xt[:0], solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="objective dimension mismatch"):
        tr_gigp(key, ThreeObjectives(0.5, n_var=D), Xs, Fs, Xt, solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="non-finite objectives"):
        tr_gigp(key, NaNObjectives(0.5, n_var=D), Xs, Fs, Xt, solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="decision dimension mismatch"):
        tr_gigp(key, ev, Xs, Fs, Xt[:, :-1], solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="dim must be"):
        tr_gigp(key, ev, Xs, Fs, Xt, F_target=Ft, metrics_target=mt, solver="nearest", dim=M + N_T)
    with pytest.raises(ValueError, match="metrics_target"):
        tr_gigp(key, ev, Xs, Fs, Xt, F_target=Ft, solver="nearest", dim=DIM)
    with pytest.raises(ValueError, match="unknown inner solver"):
        tr_gigp(key, ev, Xs, Fs, Xt, solver="bfgs", dim=DIM)
    with pytest.raises(ValueError, match="unit box"):
        tr_gigp(key, ev, Xs + 2.0, Fs, Xt, solver="nearest", dim=DIM)
    with pytest.raises(KeyError, match="fell"):
        tr_gigp(key, ev, Xs, Fs, Xt, F_target=Ft, metrics_target={"reversed": mt["reversed"]}, dim=DIM)
    with pytest.raises(ValueError, match="population_size"):
        tr_gigp(key, ev, Xs, Fs, Xt, solver="es", solver_options=dict(population_size=1), dim=DIM)


def test_sim_style_fn_returning_an_evaluation_is_unpacked():
    """trgo_jax.sim evaluators' .fn return an objectives.Evaluation (F and a metrics dict)."""
    from trgo_jax.objectives import Evaluation
    from trgo_jax.transfer.evaluation import CountedEvaluator

    class EvaluationZDT(ShiftedZDT1):
        def fn(self, X):
            F, met = super().fn(X)
            return Evaluation(F, {"fell": met["fell"], "reversed": met["reversed"]})

    X = np.asarray(jax.random.uniform(jax.random.key(1), (9, D)))
    ev = CountedEvaluator(EvaluationZDT(0.5, n_var=D, jittable=True))
    F, met = jax.jit(ev.fn)(X)
    F_ref, met_ref = shifted_zdt1(X, 0.5)
    np.testing.assert_allclose(np.asarray(F), F_ref, rtol=1e-6)
    np.testing.assert_array_equal(np.asarray(met["fell"]), met_ref["fell"])
    assert ev.fn == ev.fn  # the same function each time, so compiled searches are reused
