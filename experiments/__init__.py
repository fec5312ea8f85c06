"""Sweeps, reports and replays over trgo_jax.

Importing trgo_jax first sets XLA's CPU flags (docs/parallel.md: the CPU scheduler that can hang a
vmapped mjx.step) before any of these modules lets JAX start a backend.
"""

import trgo_jax

del trgo_jax  # imported for its side effect only
