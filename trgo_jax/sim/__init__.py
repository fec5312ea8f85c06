"""Simulation backends behind one evaluator interface (SPEC section 5).

``make_evaluator(terrain, backend=...)`` returns an :class:`~trgo_jax.sim.evaluator.Evaluator`:
decision vectors ``X (N, 54)`` in ``[0, 1]`` in, objectives ``F (N, 2)`` and per-individual
metrics out.
"""

from trgo_jax.sim.evaluator import BACKENDS, IMPLS, Evaluator, make_evaluator, pick_backend, pick_impl

__all__ = ["BACKENDS", "IMPLS", "Evaluator", "make_evaluator", "pick_backend", "pick_impl"]
