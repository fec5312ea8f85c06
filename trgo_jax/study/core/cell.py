"""A finished cell of a study: one run of (phase, terrain, algorithm, strategy, seed), as the run
writes it and as everything else reads it (the report, compare, replay, the run folder's checks).

Its two files, in ``cells/`` (a source run's in ``source/``):

- ``ID.npz``: the final population ``X`` (N, D), ``F`` (N, 2) and the metrics of its rows
  (``pop_<metric>``, ``METRIC_KEYS``); the per-generation history (``hist_<key>``,
  ``HISTORY_KEYS``, generation 0 the initial population; ``hist_F`` (G + 1, N, 2) the
  population's objectives, NaN in invalid rows); a source run's POP_S (``pop_s_X``,
  ``pop_s_F``); ``info``, the JSON of the cell's identity and provenance (``INFO_FIELDS``);
- ``ID.json``: the same identity and provenance, the history but ``F``, and the final
  population's objectives with the metrics the report needs (``final``, ``FINAL_METRICS``):
  enough to rebuild the report, so a published folder keeps these alone, gzip-compressed
  (``ID.json.gz``, :func:`json_files`).

The .npz is written last: with the JSON, it marks the cell finished. Nothing here imports JAX.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trgo_jax.study.core import integrity
from trgo_jax.study.core.grid import Unit

# f1_mean/f2_mean: over the whole population, the penalty included; *_walking: over the rows that
# neither fell nor reversed, with their share walking_fraction (NaN means where none walks)
HISTORY_KEYS = ("gen", "evals", "wall_s", "f1_mean", "f2_mean", "f1_min", "f2_min", "hv",
                "success_rate", "offspring_success_rate", "front_size", "f1_mean_walking", "f2_mean_walking",
                "walking_fraction", "F")  # F: (N, 2) population objectives
METRIC_KEYS = ("wv", "fs", "dtheta", "dx", "dy", "displacement", "fell", "reversed", "reached", "success", "stuck",
               "body_contact")
# the final population's per-individual metrics a cell's JSON keeps for the report
FINAL_METRICS = ("fell", "reversed", "wv")
# what a cell's files record of it besides its arrays, in the order they write it
INFO_FIELDS = ("cell", "phase", "terrain", "algorithm", "strategy", "seed", "init_evals", "init_wall_s",
               "backend", "solver", "impl", "robot", "collider", "penalty", "code", "machine", "segments",
               "hv_ref", "protocol")


@dataclass(frozen=True, kw_only=True, eq=False)
class Cell:
    """One finished run. ``history``: key -> (G + 1,) per generation (``HISTORY_KEYS`` but F;
    ``evals`` and ``wall_s`` cumulative, the initial population charged); ``F`` (N, 2): the final
    population's objectives (f1 = 1/Wv, f2 = St), ``pop``: metric -> (N,) of its rows (the
    ``FINAL_METRICS`` alone when read from a JSON), ``X`` (N, D) (None when read from a JSON),
    ``hist_F`` (G + 1, N, 2) (from the .npz), ``pop_s``: a source run's POP_S (X_s, F_s).
    Provenance fields are None where the cell does not record them (older files)."""

    phase: str = "target"  # "source" | "target"
    terrain: str  # the terrain's name, as results are filed
    algorithm: str
    strategy: str  # "random" for a source run
    seed: int
    history: dict = field(default_factory=dict)
    F: np.ndarray | None = None
    pop: dict = field(default_factory=dict)
    X: np.ndarray | None = None
    hist_F: np.ndarray | None = None
    pop_s: tuple[np.ndarray, np.ndarray] | None = None
    init_evals: int = 0  # simulations of the initial population
    init_wall_s: float = 0.0
    backend: str | None = None
    solver: str | None = None
    impl: str = "jax"  # the MJX implementation; cells from before Warp ran MJX-JAX
    robot: str | None = None
    collider: str | None = None
    penalty: float | None = None  # the objective value of a failed gait
    code: str | None = None
    machine: str | None = None
    segments: tuple[dict, ...] = ()  # which code on which machine computed generations (from, to]
    hv_ref: tuple[float, ...] | None = None
    protocol: dict | None = None  # the config fields that decide its numbers (runfolder.protocol)
    file: Path | None = None  # where it was read from

    @property
    def id(self) -> str:
        """The name its files are filed under (``trgo_jax.study.core.grid``)."""
        return Unit(self.phase, self.terrain, self.algorithm, self.strategy, (self.seed,)).cell_id(self.seed)

    def info(self) -> dict:
        """Identity and provenance as the files record them (``INFO_FIELDS``)."""
        out = {"cell": self.id}
        out.update({k: getattr(self, k) for k in INFO_FIELDS[1:]})
        out["segments"], out["hv_ref"] = list(self.segments), None if self.hv_ref is None else list(self.hv_ref)
        return out


def _from_info(info: dict, file: Path, **arrays) -> Cell:
    if not isinstance(info, dict):
        raise ValueError(f"{file} records no cell (a {type(info).__name__}, not a mapping of its fields)")
    kw = {k: info[k] for k in INFO_FIELDS[1:] if info.get(k) is not None}
    kw["segments"] = tuple(info.get("segments") or ())
    if "hv_ref" in kw:
        kw["hv_ref"] = tuple(kw["hv_ref"])
    try:
        return Cell(**kw, **arrays, file=file)
    except TypeError as err:  # a record without its identity
        raise ValueError(f"{file} is not a cell's record ({err})") from None


def json_files(folder: Path) -> list[Path]:
    """The cells' JSON files of ``folder``, ``ID.json`` or ``ID.json.gz``, sorted by cell name."""
    folder = Path(folder)
    files = list(folder.glob("*.json")) + list(folder.glob("*.json.gz"))
    return sorted(files, key=lambda p: p.name.removesuffix(".gz"))


def read_cell(path: Path) -> Cell:
    """The cell of one ``.npz``, ``.json`` or ``.json.gz`` file (not verified: :func:`load_cells` verifies).
    Raises ValueError where the file records no cell. A JSON without the final population
    (written before it was kept) gives ``F`` None."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path) as z:
            a = {k: z[k] for k in z.files}
        pop_s = (a["pop_s_X"], a["pop_s_F"]) if "pop_s_X" in a else None
        return _from_info(json.loads(str(a["info"])), path, X=a["X"], F=a["F"], hist_F=a.get("hist_F"), pop_s=pop_s,
                          history={k[5:]: v for k, v in a.items() if k.startswith("hist_") and k != "hist_F"},
                          pop={k[4:]: v for k, v in a.items() if k.startswith("pop_") and not k.startswith("pop_s_")})
    raw = integrity.read_json(path)
    if not (isinstance(raw, dict) and isinstance(raw.get("history", {}), dict)):
        raise ValueError(f"{path} records no cell (not a mapping of its fields and history)")
    raw = dict(raw)
    history = {k: np.asarray(v) for k, v in raw.pop("history", {}).items()}
    final = raw.pop("final", None)
    F, pop = final_from_json(final) if final is not None else (None, {})
    return _from_info(raw, path, history=history, F=F, pop=pop)


def write_cell(path: Path, cell: Cell) -> None:
    """Write a finished cell's ``path`` (.npz) and its JSON beside it, the .npz last. Its
    ``history`` holds every ``HISTORY_KEYS`` but F (lists or arrays), ``hist_F`` the objectives
    per generation and ``pop`` every ``METRIC_KEYS``."""
    path = Path(path)
    info = cell.info()
    arrays = {"X": cell.X, "F": cell.F}
    arrays.update({f"hist_{k}": np.asarray(cell.hist_F if k == "F" else cell.history[k]) for k in HISTORY_KEYS})
    arrays.update({f"pop_{k}": cell.pop[k] for k in METRIC_KEYS})
    if cell.pop_s is not None:
        arrays["pop_s_X"], arrays["pop_s_F"] = cell.pop_s
    arrays["info"] = np.array(json.dumps(info))
    history = {k: np.asarray(cell.history[k]).tolist() for k in HISTORY_KEYS if k != "F"}
    final = final_to_json(cell.F, {k: cell.pop[k] for k in FINAL_METRICS})
    integrity.write_text(path.with_suffix(".json"), json.dumps(dict(info, history=history, final=final), indent=1))
    integrity.savez(path, arrays)


def final_to_json(F: np.ndarray, pop: dict[str, np.ndarray]) -> dict:
    """A cell's final ``F`` and metrics as JSON values that read back to the same arrays:
    each float as the shortest text of its own precision (float32 or float64), flags as 0/1."""
    def values(a):
        a = np.asarray(a)
        if a.dtype == bool:
            return a.astype(int).tolist()
        return np.vectorize(lambda x: float(str(x)), otypes=[float])(a).tolist() if a.size else []
    arrays = {"F": np.asarray(F), **{k: np.asarray(v) for k, v in pop.items()}}
    return {**{k: values(a) for k, a in arrays.items()}, "dtype": {k: str(a.dtype) for k, a in arrays.items()}}


def final_from_json(final: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(F, metrics) from :func:`final_to_json`'s output."""
    arrays = {k: np.asarray(v, dtype=final["dtype"][k]) for k, v in final.items() if k != "dtype"}
    return arrays.pop("F").reshape(-1, 2), arrays


def verified(root: Path, paths, skipped: list) -> list[Path]:
    """The ``paths`` that pass verification (trgo_jax.study.core.integrity); (path relative to
    ``root``, why) of each other one is appended to ``skipped``."""
    good = []
    for path in paths:
        problem = integrity.verify(path, record=False)
        if problem is None:
            good.append(path)
        else:
            skipped.append((str(path.relative_to(root)), problem))
    return good


def load_cells(root: Path, phase: str = "target", skipped: list | None = None) -> list[Cell]:
    """The finished cells of a run folder's phase, sorted by name.

    A folder without any ``.npz`` (a published folder keeps only the ``.json.gz``) is read from
    the JSON files, with ``X`` None. Where ``.npz`` files exist, a JSON without one is a cell
    whose writing was cut off (the ``.npz`` comes last and marks it finished) and is left out.
    Every file read is verified first; one that fails is left out, and (path relative to
    ``root``, why: "fails its checksum ...") is appended to ``skipped``. Raises ValueError when
    a JSON-only folder holds cells written before the JSON kept the final population."""
    root = Path(root)
    folder = root / ("source" if phase == "source" else "cells")
    skipped = [] if skipped is None else skipped
    files = sorted(folder.glob("*.npz")) or json_files(folder)
    cells = [read_cell(p) for p in verified(root, files, skipped)]
    old = [c.file.name for c in cells if c.F is None]
    if old:
        raise ValueError(f"{len(old)} result(s) in {folder} ({old[0]}, ...) have neither their .npz nor the final "
                         "population in their JSON (written before the JSON kept it): the report cannot be "
                         "rebuilt from them, and the one there is kept")
    return cells
