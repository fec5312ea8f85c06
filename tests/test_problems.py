"""Test problems: values at known points, fronts on the true front, jit and bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trgo_jax import problems
from trgo_jax.moea import hypervolume
from trgo_jax.moea.operators import dominance_matrix


@pytest.mark.parametrize("name", sorted(problems.PROBLEMS))
def test_pareto_set_maps_onto_front_and_jits(name):
    p = problems.get(name)
    rng = np.random.default_rng(0)
    X = rng.random((64, p.n_var)).astype(np.float32)
    # the Pareto set: distance variables at their optimum (0 for ZDT, 0.5 for DTLZ2)
    X[:, (p.n_obj - 1 if name == "dtlz2" else 1):] = 0.5 if name == "dtlz2" else 0.0
    F = np.asarray(jax.jit(p.fn)(jnp.asarray(X)))
    assert F.shape == (64, p.n_obj) and np.isfinite(F).all()
    if name == "dtlz2":
        np.testing.assert_allclose(np.linalg.norm(F, axis=1), 1.0, atol=1e-5)
    elif name != "zdt3":  # ZDT3's Pareto set maps to a superset of its disconnected front
        front = np.asarray(p.pareto_front(2000))
        d = np.min(np.linalg.norm(F[:, None] - front[None], axis=-1), axis=1)
        assert d.max() < 2e-3
    # random points never dominate the true front
    front = p.pareto_front()
    R = p(jax.random.uniform(jax.random.key(1), (200, p.n_var)))
    assert not bool(jnp.any(dominance_matrix(jnp.concatenate([R, front]))[:200, 200:]))


@pytest.mark.parametrize("name", sorted(problems.PROBLEMS))
def test_front_hypervolume_matches_constant(name):
    p = problems.get(name)
    hv = float(hypervolume(p.pareto_front(4000 if p.n_obj == 2 else 500), jnp.asarray(p.hv_ref)))
    # a finite sample of the front dominates a little less than the front itself
    assert p.hv_front * (0.95 if p.n_obj == 3 else 0.999) < hv <= p.hv_front + 1e-6


def test_zdt1_known_value():
    X = jnp.zeros((1, 30)).at[0, 0].set(0.25)
    np.testing.assert_allclose(np.asarray(problems.zdt1()(X)), [[0.25, 0.5]], atol=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match=r"\(N, 30\)"):
        problems.zdt1()(jnp.zeros((3, 10)))
    with pytest.raises(ValueError, match="n_var"):
        problems.zdt2(n_var=1)
    with pytest.raises(ValueError, match="unknown problem"):
        problems.get("zdt5")
    with pytest.raises(ValueError, match="n_obj"):
        problems.dtlz2(n_obj=1)
