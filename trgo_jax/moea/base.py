"""What the three algorithms share: input checks, config checks, and the ask/tell protocol.

An algorithm is any object with pure methods `init(key, X, F) -> state`, `ask(key, state) ->
(X_new, state)`, `tell(state, X_new, F_new) -> state` and `population(state) -> (X, F)`
(`check_algorithm`). The built-in ones are frozen dataclasses holding only their frozen config:
two with equal configs compare and hash equal, so they can be static arguments of `jax.jit`
without recompiling. Shape checks run at trace time (shapes are static); values are repaired, not
checked: X is clipped into the unit box (NaN -> 0.5) and non-finite objectives become the worst
finite value.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from trgo_jax.moea.operators import repair_clip, sanitize_objectives


def check_population(name: str, X, F, min_size: int) -> tuple[jax.Array, jax.Array]:
    """Validate X: (N, D), F: (N, M) with N >= min_size, M >= 2; return repaired float arrays."""
    X, F = jnp.asarray(X), jnp.asarray(F)
    if X.ndim != 2:
        raise ValueError(f"{name}: X must be (N, D), got shape {X.shape}")
    if F.ndim != 2:
        raise ValueError(f"{name}: F must be (N, M), got shape {F.shape}")
    if X.shape[0] != F.shape[0]:
        raise ValueError(f"{name}: X has {X.shape[0]} rows but F has {F.shape[0]}")
    if F.shape[1] < 2:
        raise ValueError(f"{name}: needs at least 2 objectives, F has shape {F.shape}")
    if X.shape[1] < 1:
        raise ValueError(f"{name}: X needs at least one variable, got shape {X.shape}")
    if X.shape[0] < min_size:
        raise ValueError(f"{name}: population of {X.shape[0]} is too small; this configuration "
                         f"needs at least {min_size} individuals")
    X = X.astype(jnp.float32) if not jnp.issubdtype(X.dtype, jnp.floating) else X
    return repair_clip(X), sanitize_objectives(F)


def check_told(name: str, X, F, n_expected: int, d: int, m: int) -> tuple[jax.Array, jax.Array]:
    """Validate what tell() receives against what ask() produced: X (n, d), F (n, m)."""
    X, F = jnp.asarray(X), jnp.asarray(F)
    if X.shape != (n_expected, d):
        raise ValueError(f"{name}.tell: X must be ({n_expected}, {d}) as returned by ask, got {X.shape}")
    if F.shape != (n_expected, m):
        raise ValueError(f"{name}.tell: F must be ({n_expected}, {m}), got {F.shape}")
    return repair_clip(X), sanitize_objectives(F)


PROTOCOL = ("init", "ask", "tell", "population")


def check_algorithm(algo, what: str = "algorithm"):
    """Return algo if it has callable init/ask/tell/population, else raise TypeError naming the
    missing methods."""
    missing = [m for m in PROTOCOL if not callable(getattr(algo, m, None))]
    if missing:
        raise TypeError(f"{what} {algo!r}, which lacks {', '.join(missing)}; an algorithm needs "
                        f"{', '.join(PROTOCOL)} (see trgo_jax.moea.base)")
    return algo


def pop_s_candidates(algo, state) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The pool a transfer source's POP_S is drawn from (its best by non-dominated sorting) after
    a run of ``algo``: ``(X (P, D), F (P, M), valid (P,) bool)``, fixed shapes, jit- and vmap-able.
    The algorithm's own ``pop_s_candidates(state)`` where it has one (MOPSO: repository and swarm,
    since its population is the repository alone), else its population with every row valid
    (NSGA-II, RM-MEDA)."""
    own = getattr(algo, "pop_s_candidates", None)
    if callable(own):
        return own(state)
    X, F = algo.population(state)
    return X, F, jnp.ones(X.shape[0], bool)


def require(cond: bool, name: str, msg: str) -> None:
    """Config validation: raise ValueError('<name>: <msg>') unless cond."""
    if not cond:
        raise ValueError(f"{name}: {msg}")


def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)
