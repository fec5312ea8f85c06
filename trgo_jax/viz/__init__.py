"""Visualisation at the edges: the Rerun sink (``rerun_sink``, its modes in ``rerun_mode``) and
static plots (``plots``).

Submodules import their heavy dependencies (rerun, matplotlib) only when used:
``from trgo_jax.viz.rerun_sink import RerunSink`` or ``trgo_jax.viz.RerunSink``.
"""

_LAZY = {"RerunSink": "rerun_sink", "cell_path": "rerun_sink", "parse_mode": "rerun_mode"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
