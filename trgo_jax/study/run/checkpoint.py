"""Checkpoints of an unfinished unit: its algorithm pytree and host-side progress in one file.

A unit checkpoints every ``checkpoint_every`` generations (and when asked to stop), written
atomically with its SHA-256 recorded (trgo_jax.study.core.integrity). A checkpoint holds the
algorithm state's leaves, the per-generation history (``HISTORY_KEYS``), the metrics of the
population's rows (``METRIC_KEYS``) and which code on which machine computed which generations.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import HISTORY_KEYS, METRIC_KEYS

VERSION = 2  # 2: the walking means and share in the history


@dataclass
class UnitState:
    """Host-side progress of a unit, checkpointed next to the algorithm pytree."""

    gen: int
    hist: list[dict]            # per seed: HISTORY_KEYS -> list over generations
    pop_metrics: list[dict]     # per seed: METRIC_KEYS -> (N,) aligned with population rows
    init_evals: list[int]
    init_wall_s: list[float]
    # provenance: which code on which machine computed generations (from, to]; the initial
    # population is generation 0, so the first segment starts at -1. A checkpoint written before
    # segments were recorded resumes with one segment whose code and machine are None
    segments: list[dict] = field(default_factory=list)

    def computed_segments(self) -> list[dict]:
        """The segments that computed something (a resume that stops at once computes nothing)."""
        return [s for s in self.segments if s["to"] > s["from"]]


class Restored(NamedTuple):
    """A unit as its checkpoint holds it."""

    states: Any  # the seeds' algorithm states, a pytree with leading axis S
    progress: UnitState


def save(path: Path, *, uid: str, states, progress: UnitState, protocol: dict | None = None) -> None:
    """Write unit ``uid``'s checkpoint (atomic, recorded in the folder's SHA256SUMS); ``protocol``:
    the config fields that decide its numbers (trgo_jax.study.core.runfolder.protocol)."""
    leaves = jax.tree_util.tree_leaves(states)
    arrays = {f"leaf_{i}": np.asarray(l) for i, l in enumerate(leaves)}
    for k in HISTORY_KEYS:
        arrays[f"hist_{k}"] = np.array([h[k] for h in progress.hist])
    for k in METRIC_KEYS:
        arrays[f"pop_{k}"] = np.stack([pm[k] for pm in progress.pop_metrics])
    arrays["init_evals"] = np.array(progress.init_evals)
    arrays["init_wall_s"] = np.array(progress.init_wall_s)
    arrays["meta"] = np.array(json.dumps({"version": VERSION, "uid": uid, "gen": progress.gen,
                                          "n_leaves": len(leaves), "segments": progress.computed_segments(),
                                          "protocol": protocol}))
    integrity.savez(path, arrays)


def load(path: Path, *, uid: str, template, n_seeds: int) -> Restored | None:
    """The unit a checkpoint holds, its algorithm state of the pytree structure of
    ``template`` (shapes only: ``jax.eval_shape`` of the algorithm's init), or None when the file
    belongs to another unit, version or algorithm state."""
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        tleaves, treedef = jax.tree_util.tree_flatten(template)
        if meta.get("version") != VERSION or meta.get("uid") != uid or meta.get("n_leaves") != len(tleaves):
            return None
        leaves = [jnp.asarray(z[f"leaf_{i}"], dtype=t.dtype) for i, t in enumerate(tleaves)]
        us = UnitState(
            gen=int(meta["gen"]),
            hist=[{k: list(z[f"hist_{k}"][i]) if k == "F" else z[f"hist_{k}"][i].tolist() for k in HISTORY_KEYS}
                  for i in range(n_seeds)],
            pop_metrics=[{k: z[f"pop_{k}"][i] for k in METRIC_KEYS} for i in range(n_seeds)],
            init_evals=z["init_evals"].tolist(), init_wall_s=z["init_wall_s"].tolist(),
            segments=meta.get("segments") or [{"from": -1, "to": int(meta["gen"]), "code": None, "machine": None}])
    return Restored(jax.tree_util.tree_unflatten(treedef, leaves), us)
