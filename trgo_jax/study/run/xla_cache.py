"""A persistent XLA compilation cache for sweeps. A study resumed or run in chunks
(``--time-limit``), another shard on the same machine and the next study of the same shapes load
their compiled generation steps from it instead of compiling them again: about 37 s a process
for ``paper_cpu``'s three algorithms on a 2-core CPU (docs/results/performance.md, "How much
of native's speed a CPU sweep keeps"). A compiled program is looked up by its own HLO, so a
cached one is the program the sweep would compile, and its numbers are the same.

Where: ``JAX_COMPILATION_CACHE_DIR`` where it is set (an empty value turns the cache off), else
``$XDG_CACHE_HOME/trgo_jax/xla`` (default ``~/.cache/trgo_jax/xla``). Not with MuJoCo Warp, whose
programs call Warp's kernels through handlers it registers in each process.
"""

from __future__ import annotations

import os
from pathlib import Path

VARIABLE = "JAX_COMPILATION_CACHE_DIR"


def default_folder() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "trgo_jax" / "xla"


def enable(backend: str, impl: str) -> str | None:
    """Point JAX's persistent compilation cache at the folder above, before the sweep compiles
    anything, for ``backend`` (``native`` or ``mjx``) and MJX's ``impl``. Returns the folder in
    use (None: no cache)."""
    if backend == "mjx" and impl == "warp":
        return None
    if VARIABLE in os.environ:  # JAX has read it: the user's choice
        return os.environ[VARIABLE] or None
    folder = default_folder()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # a read-only home: compile as without a cache
    import jax

    jax.config.update("jax_compilation_cache_dir", str(folder))
    if "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" not in os.environ:  # JAX keeps only compiles over 1 s
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    return str(folder)
