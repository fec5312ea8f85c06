"""Sharding over local devices, sharding-invariant sums, and multi-host start-up (docs/parallel.md).

    m = parallel.mesh()                          # ("pop",) over all local devices
    X0, F0 = parallel.shard((X0, F0), m, "pop")  # X0 (N, D): rows split over the devices
    m2 = parallel.mesh((2, 2), ("seed", "pop"))  # seeds over 2 devices, population over 2
    keys = parallel.shard(keys, m2, "seed")      # keys (S, ...)
    XS = parallel.shard(XS, m2, "seed", "pop")   # XS (S, N, D)

Nothing else changes: `jax.jit` propagates the input sharding through an algorithm's ask/tell
and the evaluator, so the same code runs on 1 CPU, on forced host devices
(`XLA_FLAGS=--xla_force_host_platform_device_count=N`) and on several GPUs. Every population
reduction in the algorithms is exact (sort, min, max, integer counts) or a `tree_sum` /
`tree_dot`, so sharded and unsharded runs give bit-identical populations
(tests/test_sharding.py). docs/parallel.md has the multi-GPU and multi-host recipes.
"""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

__all__ = ["mesh", "shard", "pad_rows", "tree_sum", "tree_dot", "initialize_distributed"]


def mesh(shape: tuple[int, ...] | None = None, axes: tuple[str, ...] = ("pop",)) -> Mesh:
    """A mesh over this process's devices (`jax.local_devices()`), with named axes.

    shape defaults to all devices on the first axis, 1 on the others. Local, not global, devices:
    under a multi-host launch each process evolves its own sweep cells (docs/parallel.md).
    """
    devices = jax.local_devices()
    shape = shape or (len(devices),) + (1,) * (len(axes) - 1)
    if len(shape) != len(axes) or int(np.prod(shape)) != len(devices):
        raise ValueError(f"mesh: shape {shape} for axes {axes} must hold the {len(devices)} local devices")
    return Mesh(np.asarray(devices).reshape(shape), axes)


def shard(tree, m: Mesh, *names: str | None):
    """Put every array of `tree` on mesh `m`, its leading axes split over the mesh axes `names`
    (`None`: not split); an array with fewer dimensions than names takes the first ones (so a
    per-seed counter (S,) follows the seed axis and a scalar is replicated).

    Each split axis must divide by its mesh axis size. Algorithms keep their population size,
    so choose N (and the seed count) as multiples; evaluation batches can be padded (`pad_rows`).
    """
    def put(x):
        spec = names[: jnp.ndim(x)]
        for i, name in enumerate(spec):
            size = 1 if name is None else m.shape[name]
            if x.shape[i] % size:
                raise ValueError(f"shard: axis {i} of an array of shape {x.shape} does not divide "
                                 f"over the {size} devices of mesh axis {name!r}; pad it (pad_rows) "
                                 f"or pick a multiple")
        return jax.device_put(x, NamedSharding(m, P(*spec)))

    return jax.tree.map(put, tree)


def pad_rows(X, multiple: int) -> tuple[np.ndarray, int]:
    """X: (N, ...) -> (X padded to a multiple of `multiple` rows with copies of its last row, N).

    Copies of a real row keep the padding a valid input (a gait that simulates normally); drop
    the rows past N from the result.
    """
    X = np.asarray(X)
    pad = (-X.shape[0]) % multiple
    return (np.concatenate([X, np.repeat(X[-1:], pad, axis=0)]) if pad else X), X.shape[0]


def tree_sum(x: jax.Array, axis: int = 0) -> jax.Array:
    """Sum over `axis` in a fixed pairwise order: (x0 + x1) + (x2 + x3) + ..., an odd last
    element carried to the next level.

    `jnp.sum` (and a matmul) over a sharded axis adds per-device partial sums, so its rounding
    depends on the device count; here every addition is one elementwise add of fixed operands,
    so the result has the same bits on 1 device or many, provided the terms themselves do not
    depend on the program: a product `a * b` fed in can be fused into a multiply-add on one
    device count and not on another (XLA does that on CPU), so sum products with `tree_dot`.
    """
    x = jnp.moveaxis(x, axis, 0)
    while x.shape[0] > 1:
        n = x.shape[0]
        pairs = x[: n - n % 2].reshape(n // 2, 2, *x.shape[1:])
        s = pairs[:, 0] + pairs[:, 1]
        x = jnp.concatenate([s, x[n - 1:]]) if n % 2 else s
    return x[0]


def _split(x: jax.Array) -> tuple[jax.Array, jax.Array]:
    """float32 x = head + tail exactly, each with at most 12 significant bits (head: x with the
    low 12 mantissa bits cleared), so a product of two parts is exact in float32."""
    bits = jax.lax.bitcast_convert_type(x, jnp.uint32) & jnp.uint32(0xFFFFF000)
    head = jax.lax.bitcast_convert_type(bits, jnp.float32)
    return head, x - head


def tree_dot(a: jax.Array, b: jax.Array, axis: int = 0) -> jax.Array:
    """`tree_sum(a * b, axis)` (a, b broadcast), the same bits on any device count.

    float32: each factor is split into two 12-bit halves (as in Dekker's exact product), so the
    four partial products are exact and a fused multiply-add cannot round differently from a
    multiply then an add; each term is within about an ulp of `a * b`, for four multiplies
    instead of one. Other dtypes: `tree_sum(a * b)`, exposed to that fusion.
    """
    if not (a.dtype == b.dtype == jnp.float32):
        return tree_sum(a * b, axis)
    ah, at = _split(a)
    bh, bt = _split(b)
    return tree_sum((ah * bh + (ah * bt + at * bh)) + at * bt, axis)


def _launched_as_several(env) -> bool:
    """True under a launcher of more than one process: an explicit TRGO_DISTRIBUTED=1 (0 turns it
    off), JAX_COORDINATOR_ADDRESS, an srun step of several tasks, or mpirun of several ranks."""
    flag = env.get("TRGO_DISTRIBUTED", "").strip()
    if flag in ("0", "1"):
        return flag == "1"
    if env.get("JAX_COORDINATOR_ADDRESS"):
        return True
    for var in ("SLURM_STEP_NUM_TASKS", "OMPI_COMM_WORLD_SIZE"):
        try:
            if int(env.get(var, "1")) > 1:
                return True
        except ValueError:
            pass
    # SLURM_NTASKS alone is not enough: a batch script has it before any srun starts the tasks,
    # and a single process waiting for its peers would hang.
    return False


def initialize_distributed() -> bool:
    """Call `jax.distributed.initialize()` when this process is one of several started by a
    cluster launcher (see `_launched_as_several`); return whether it did (or already had).

    Call it first thing in `main()`, before any JAX computation. On a single machine it does
    nothing and returns False. Under SLURM and Open MPI, JAX reads the coordinator, process count
    and rank from the launcher's environment; elsewhere set JAX_COORDINATOR_ADDRESS (host:port of
    process 0), JAX_NUM_PROCESSES and JAX_PROCESS_ID. JAX_LOCAL_DEVICE_IDS (e.g. 0,1,2,3) picks
    the GPUs of this process; without it JAX gives each SLURM/MPI task one GPU, the one of its
    local rank.
    """
    if jax.distributed.is_initialized():
        return True
    if not _launched_as_several(os.environ):
        return False
    kwargs = {}
    for var, arg in (("JAX_NUM_PROCESSES", "num_processes"), ("JAX_PROCESS_ID", "process_id")):
        if os.environ.get(var):
            kwargs[arg] = int(os.environ[var])
    jax.distributed.initialize(**kwargs)
    return True

