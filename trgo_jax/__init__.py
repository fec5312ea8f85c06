"""trgo_jax: evolutionary gait transfer (Tr-GO) for legged robots (the paper's 18-DOF hexapod by
default, any :class:`trgo_jax.robots.Robot`) in JAX and MuJoCo MJX."""

import os as _os

# XLA-CPU can deadlock inside a vmapped mjx.step at large batch with the concurrency-optimised
# scheduler (jax 0.10; docs/parallel.md). The flag must be set before the XLA backend starts.
_flag = "--xla_cpu_enable_concurrency_optimized_scheduler=false"
if _flag not in _os.environ.get("XLA_FLAGS", ""):
    _os.environ["XLA_FLAGS"] = (_os.environ.get("XLA_FLAGS", "") + " " + _flag).strip()

__version__ = "0.1.0"

# `minimize` and the algorithms load on first use, so that `import trgo_jax` stays cheap and
# XLA_FLAGS above is set before anything imports JAX.
_LAZY = {"minimize": "trgo_jax.moea.optimize", "MinimizeResult": "trgo_jax.moea.optimize",
         "GenerationInfo": "trgo_jax.moea.callbacks"}
_SUBMODULES = ("moea", "problems", "robots")

__all__ = ["minimize", "MinimizeResult", "GenerationInfo", "moea", "problems", "robots", "__version__"]


def __getattr__(name):
    import importlib

    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _SUBMODULES:
        return importlib.import_module(f"trgo_jax.{name}")
    raise AttributeError(f"module 'trgo_jax' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
