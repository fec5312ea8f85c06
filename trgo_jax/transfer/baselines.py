"""The initial-population strategies without transfer learning: each fills an ``Assembly``
(``population.py``) with exactly ``n`` evaluated rows. See ``strategies.py`` for the registry.

- ``random``: ``n`` random target samples (``n`` simulations).
- ``platdata`` (the paper's PlatData): ``POP_S`` re-evaluated on the target (``m``), plus
  ``n - m`` random target samples. Total ``n``.
- ``mutation``: ``POP_S`` re-evaluated (``m``), plus ``n - m`` polynomial mutants of its members
  (member ``i mod m`` for mutant ``i``: each member mutated equally often), evaluated. Total ``n``.
- ``best_of_k``: ``k >= n`` random target samples evaluated, the best ``n`` kept by
  (non-dominated rank, crowding distance). Total ``k``.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.moea.nsga2 import NSGA2Config
from trgo_jax.moea.operators import polynomial_mutation

from .evaluation import take
from .population import Assembly, best_by_nds, sample

# NSGA-II's mutation: distribution index 20, each variable with probability 1/D
MUTATION_ETA = NSGA2Config().eta_m
# redraws of a mutant the operator left equal to its parent (no variable drawn: probability
# (1 - 1/D)^D ~ 0.37 per draw, so 32 draws leave one unchanged with probability ~1e-14)
MUTATION_TRIES = 32


def mutants(key: jax.Array, X, eta: float = MUTATION_ETA, tries: int = MUTATION_TRIES) -> np.ndarray:
    """Polynomial mutants (``trgo_jax.moea.operators.polynomial_mutation``, bounded, each variable
    with probability 1/D) of the rows of ``X: (N, D)`` in the unit box, float64. A row the draw
    left equal to its parent is drawn again, up to ``tries`` times, so that every mutant is a new
    gait (not a re-evaluated copy)."""
    with jax.enable_x64(True):  # float64 keeps the variables the draw leaves alone exact
        return np.clip(np.asarray(_mutants(key, jnp.asarray(X, jnp.float64), eta, tries)), 0.0, 1.0)


@partial(jax.jit, static_argnames=("eta", "tries"))
def _mutants(key, X, eta, tries):
    def redraw(out, k):
        same = jnp.all(out == X, axis=1, keepdims=True)
        return jnp.where(same, polynomial_mutation(k, X, eta), out), None

    return jax.lax.scan(redraw, X, jax.random.split(key, tries))[0]


def random_samples(asm: Assembly, key, n: int, sample_fn) -> None:
    asm.simulate("target_samples", sample(sample_fn, key, n, None))


def platdata(asm: Assembly, key, n: int, Xs, sample_fn) -> None:
    asm.simulate("source_reeval", Xs)
    if n > len(Xs):
        asm.simulate("target_samples", sample(sample_fn, key, n - len(Xs), Xs.shape[1]))


def mutation(asm: Assembly, key, n: int, Xs) -> None:
    m = len(Xs)
    asm.simulate("source_reeval", Xs)
    if n > m:
        asm.simulate("mutants", mutants(key, Xs[np.arange(n - m) % m]))


def best_of_k(asm: Assembly, key, n: int, k: int, sample_fn, n_dim: int | None) -> None:
    X = sample(sample_fn, key, k, n_dim)
    F, metrics = asm.simulate("target_samples", X, keep=False)
    pick = best_by_nds(F, n)
    asm.add(X[pick], F[pick], take(metrics, pick))
