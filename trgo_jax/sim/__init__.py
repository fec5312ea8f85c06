"""Simulation backends behind one evaluator interface (docs/simulation.md).

``make_evaluator(terrain, backend=..., robot=...)`` returns an
:class:`~trgo_jax.sim.evaluator.Evaluator`: the robot's decision vectors ``X (N, n_params)`` in
``[0, 1]`` in, an :class:`~trgo_jax.objectives.Evaluation` (objectives ``F (N, 2)`` and
per-individual metrics) out.
"""

from trgo_jax.objectives import Evaluation
from trgo_jax.sim.evaluator import (BACKENDS, COLLIDERS, IMPLS, Evaluator, make_evaluator, pick_backend, pick_collider,
                                    pick_impl)

__all__ = ["BACKENDS", "COLLIDERS", "IMPLS", "Evaluation", "Evaluator", "make_evaluator", "pick_backend", "pick_collider",
           "pick_impl"]
