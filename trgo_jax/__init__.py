"""trgo_jax: evolutionary gait transfer (Tr-GO) for an 18-DOF hexapod in JAX and MuJoCo MJX."""

import os as _os

# XLA-CPU can deadlock inside a vmapped mjx.step at large batch with the concurrency-optimised
# scheduler (MJX-NOTES.md). The flag must be set before the XLA backend starts.
_flag = "--xla_cpu_enable_concurrency_optimized_scheduler=false"
if _flag not in _os.environ.get("XLA_FLAGS", ""):
    _os.environ["XLA_FLAGS"] = (_os.environ.get("XLA_FLAGS", "") + " " + _flag).strip()

__version__ = "0.1.0"
