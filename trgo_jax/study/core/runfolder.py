"""The run folder of a study: its layout, its recorded config, and the checks that keep one
folder to one protocol and one physics (docs/reliability.md)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import read_cell, verified
from trgo_jax.study.core.console import say
from trgo_jax.study.core.grid import Unit
from trgo_jax.study.core.schema import ConfigError, SweepConfig


# --------------------------------------------------------------------------- files

class RunFolder:
    """Layout of a run folder.

    config.yaml            the resolved config (a restart with another config is refused)
    source/ALG__sSEED.npz  source run: final population, history, POP_S (X_s, F_s)
    cells/ID.npz, ID.json  one target cell: final population X, F and its metrics (pop_*), the
                         per-generation history (hist_*, hist_F: (G + 1, N, 2) objectives)
    checkpoints/UID.npz    the latest checkpoint of an unfinished unit
    SHA256SUMS             in the folder and in source/, cells/, checkpoints/: the SHA-256 of
                         every file written there (trgo_jax.study.core.integrity)
    quarantine/            files that failed verification, moved aside (their units recompute)
    locks/HOST__PID.json   one per running sweep (trgo_jax.study.core.lock)
    summary.csv, report.md, plots/*.png
    external_cells.txt     optional: target cell ids, one a line, finished and kept in another copy
                         of this run folder; they count as finished here (a study split between
                         machines that do not exchange every result)

    A result counts as finished when its .npz and .json are verified: :meth:`repair` checks every
    file before a sweep computes, and moves any that fails into quarantine/.
    """

    EXTERNAL = "external_cells.txt"
    CONFIG = "config.yaml"

    def __init__(self, root: Path):
        self.root = Path(root)
        self.source = self.root / "source"
        self.cells = self.root / "cells"
        self.checkpoints = self.root / "checkpoints"
        self.plots = self.root / "plots"

    def repair(self) -> list[Path]:
        """Verify the folder's results and checkpoints; quarantine (and name) each that fails.
        Returns the paths moved."""
        return integrity.repair(self.root, [self.source, self.cells, self.checkpoints], ("*.npz", "*.json"), say=say)

    def drop_finished_checkpoints(self, finished: list[Unit]) -> None:
        """Remove the checkpoints of units whose cells are all written: a sweep killed between
        writing a unit's cells and removing its checkpoint leaves one behind, which no resume
        reads and which would mark the folder unfinished (trgo publish)."""
        for u in finished:
            path = self.checkpoint_path(u)
            if path.exists():
                path.unlink(missing_ok=True)
                say(f"{path.relative_to(self.root)} removed: its unit {u.uid} has every cell written")

    def compact(self) -> None:
        for folder in (self.root, self.source, self.cells, self.checkpoints):
            integrity.compact(folder)

    def external_cells(self) -> set[str]:
        path = self.root / self.EXTERNAL
        return set(path.read_text().split()) if path.exists() else set()

    def create(self) -> None:
        for d in (self.root, self.source, self.cells, self.checkpoints, self.plots):
            d.mkdir(parents=True, exist_ok=True)

    def result_path(self, phase: str, cid: str) -> Path:
        return (self.source if phase == "source" else self.cells) / f"{cid}.npz"

    def checkpoint_path(self, unit: Unit) -> Path:
        return self.checkpoints / f"{unit.uid}.npz"

    def done(self, unit: Unit) -> bool:
        """Every cell of the unit has its result files, .npz and .json (or, for target cells, is
        listed in external_cells.txt; source runs are always needed here, by the targets).
        Files are verified once, by :meth:`repair`, before the sweep computes."""
        external = self.external_cells() if unit.phase != "source" else set()
        return all(c in external or (self.result_path(unit.phase, c).exists()
                                      and self.result_path(unit.phase, c).with_suffix(".json").exists())
                   for c in unit.cell_ids())


def check_writable(root: Path) -> None:
    """Fail before any compute if the run folder cannot be created or written."""
    try:
        root.mkdir(parents=True, exist_ok=True)
        probe = root / f".write-probe-{os.getpid()}"
        probe.write_text("ok")
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"output folder {str(root)!r} is not writable: {err.strerror or err}") from None


GRID_FIELDS = ("targets", "algorithms", "strategies", "seeds")
IDENTITY_FIELDS = GRID_FIELDS + ("name", "description")


def protocol(cfg: SweepConfig) -> dict:
    """The fields of the resolved config that decide a cell's numbers: all but its name,
    description and grid (a folder may grow its grid). Every result and checkpoint records them,
    so a folder whose config.yaml is lost still says what made its results."""
    return json.loads(json.dumps({k: v for k, v in cfg.to_dict().items() if k not in IDENTITY_FIELDS}))


def recorded_config(run: RunFolder) -> tuple[dict | None, str | None]:
    """(the config recorded in the folder, or None; why it cannot be read, or None). Read only."""
    path = run.root / RunFolder.CONFIG
    if not path.exists():
        return None, None
    problem = integrity.verify(path, record=False)
    if problem is None:
        old = yaml.safe_load(path.read_text())
        if isinstance(old, dict):
            return old, None
        problem = f"is not a mapping of config fields (a {type(old).__name__})"
    return None, problem


def checkpoint_meta(path: Path) -> dict:
    """What a checkpoint file records of itself (trgo_jax.study.run.checkpoint): version, uid,
    generation, ``segments`` and ``protocol`` ({} if it cannot be read)."""
    try:
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
    except (ValueError, KeyError, AttributeError, OSError):
        return {}
    return meta if isinstance(meta, dict) else {}


class Recorded(NamedTuple):
    """What a result or checkpoint of a run folder records of what made it."""

    name: str  # its path in the folder
    protocol: dict | None  # None: not recorded
    physics: list[tuple[str, str, str]]  # (backend, impl, solver) of it and of its segments


def _physics(parts) -> list[tuple[str, str, str]]:
    return [(p["backend"], p.get("impl", "jax"), p["solver"]) for p in parts
            if isinstance(p, dict) and "backend" in p and "solver" in p]


def recorded_results(run: RunFolder) -> list[Recorded]:
    """What every verified result (its JSON) and checkpoint (its meta) records. Files that fail
    verification are left out (the sweep quarantines them). Read only."""
    out = []
    for folder in (run.source, run.cells):
        for path in verified(run.root, sorted(folder.glob("*.json")), []):
            name = str(path.relative_to(run.root))
            try:
                c = read_cell(path)
            except ValueError:  # records no cell: nothing about what made it
                out.append(Recorded(name, None, []))
                continue
            own = ({"backend": c.backend, "impl": c.impl, "solver": c.solver}
                   if c.backend is not None and c.solver is not None else None)
            out.append(Recorded(name, c.protocol, _physics([own, *c.segments])))
    for path in verified(run.root, sorted(run.checkpoints.glob("*.npz")), []):
        meta = checkpoint_meta(path)
        out.append(Recorded(str(path.relative_to(run.root)), meta.get("protocol"), _physics(meta.get("segments") or [])))
    return out


def _differ(a: dict, b: dict) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def check_results_match(run: RunFolder, cfg: SweepConfig, config_problem: str | None) -> int:
    """Refuse a config other than the one every result and checkpoint of the folder records
    (:func:`protocol`); with the folder's config.yaml missing or unreadable (``config_problem``),
    also refuse results that record none. Returns the number of results checked. Read only."""
    mine, unrecorded, results = protocol(cfg), [], recorded_results(run)
    restore = (f"restore {RunFolder.CONFIG} (from a copy of the folder, or from quarantine/ if a sweep moved a "
               "damaged one there), " if config_problem is not None else "")
    for rec in results:
        theirs = rec.protocol
        if theirs is None:
            unrecorded.append(rec.name)
        elif theirs != mine:
            raise ConfigError(
                f"run folder {str(run.root)!r} holds results of another config ({rec.name} records other values of "
                f"the fields {', '.join(_differ(theirs, mine))}); {restore}pass --fresh to discard them, or "
                "--out for another folder")
    if config_problem is not None and unrecorded:
        raise ConfigError(
            f"run folder {str(run.root)!r} holds results, but its {RunFolder.CONFIG} {config_problem} and "
            f"{len(unrecorded)} of them ({unrecorded[0]}{', ...' if len(unrecorded) > 1 else ''}) do not record "
            f"the config that made them; {restore}pass --fresh to discard them, or --out for another folder")
    return len(results)


def config_must_be_written(run: RunFolder, cfg: SweepConfig) -> bool:
    """Whether the folder's config.yaml must be (re)written for `cfg`. Raises ConfigError when
    the folder holds another config's results (:func:`check_results_match`). Read only.

    A config that only adds to the grid (more targets, algorithms, strategies or seeds, every
    other field equal) may reuse the folder: finished cells keep their numbers, because keys
    depend on a cell's identity only, and the recorded config becomes the larger one.
    """
    old, problem = recorded_config(run)
    resolved = cfg.to_dict()
    if old is not None and "robot" not in old:  # recorded before configs named their robot
        old = {**old, "robot": "hexapod"}
    if old is not None and old != resolved:
        diff = _differ(old, resolved)
        grows = all(k in IDENTITY_FIELDS for k in diff) and all(
            isinstance(old.get(k, []), list) and set(map(str, old.get(k, []))) <= set(map(str, resolved[k]))
            for k in GRID_FIELDS)
        if not grows:
            raise ConfigError(
                f"run folder {str(run.root)!r} holds results of another config (fields differ: "
                f"{', '.join(diff)}); pass --fresh to discard them or --out for another folder")
    check_results_match(run, cfg, problem or ("is missing" if old is None else None))
    return old != resolved


def prepare_run_folder(run: RunFolder, cfg: SweepConfig, fresh: bool) -> None:
    """Record the resolved config; refuse to mix two configs in one folder
    (:func:`config_must_be_written`). --fresh first deletes every earlier result.

    A config.yaml that is missing or cannot be read is named, moved into quarantine/ and
    replaced by this run's where every result beside it records this config
    (:func:`check_results_match`); their files are still verified one by one, and their physics
    is checked against this run's (check_same_simulation).
    """
    check_writable(run.root)
    path = run.root / RunFolder.CONFIG
    if fresh:
        for d in (run.source, run.cells, run.checkpoints, run.plots, run.root / integrity.QUARANTINE):
            if d.exists():
                shutil.rmtree(d)
        for f in ("summary.csv", "report.md", RunFolder.EXTERNAL, RunFolder.CONFIG, integrity.SUMS):
            (run.root / f).unlink(missing_ok=True)
    write = config_must_be_written(run, cfg)
    old, problem = recorded_config(run)
    results = len(recorded_results(run)) if write and old is None else 0
    if problem is not None:
        dest = integrity.quarantine(path, run.root)
        said = f", which the {results} result(s) beside it record (each is verified)" if results else ""
        say(f"{RunFolder.CONFIG} {problem}; moved to {dest.relative_to(run.root)} and replaced by this "
            f"run's config{said}")
    elif results:
        say(f"{RunFolder.CONFIG} is missing; written again from this run's config, which the {results} "
            "result(s) here record")
    run.create()
    if write:
        integrity.write_text(path, yaml.safe_dump(cfg.to_dict(), sort_keys=False))


def recorded_simulations(run: RunFolder) -> dict[tuple, str]:
    """(backend, impl, solver) of the verified results and checkpoints in a run folder, each with
    one file that has it. Cells and checkpoints from before these were recorded say nothing. Read
    only."""
    seen: dict[tuple, str] = {}
    for rec in recorded_results(run):
        for physics in rec.physics:
            seen.setdefault(physics, Path(rec.name).name)
    return seen


def check_same_simulation(run: RunFolder, sim: dict) -> None:
    """Refuse to resume a run folder with other physics than its results were computed with:
    their objectives differ (a study does not mix MJX-JAX and Warp, or two solvers)."""
    now = (sim["backend"], sim["impl"], sim["solver"])
    other = {k: f for k, f in recorded_simulations(run).items() if k != now}
    if other:
        (b, i, s), name = next(iter(sorted(other.items())))
        raise ConfigError(
            f"run folder {str(run.root)!r} holds results simulated with backend {b}, impl {i}, solver {s} "
            f"({name}); this run would simulate with backend {now[0]}, impl {now[1]}, solver {now[2]}. "
            "Resume it where the same physics applies (--backend, simulation.impl and the solver in the "
            "config; impl 'auto' picks warp only on an NVIDIA GPU with warp-lang installed), or pass "
            "--fresh or another --out")
