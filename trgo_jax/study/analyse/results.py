"""The results of a run folder as the report reads them: finished cells, their final
populations, and last-generation statistics.

A cell's JSON alone can rebuild the report (a committed results folder keeps no ``.npz``): it
holds the histories and the final population's objectives and the metrics the report needs
(``final``, :func:`final_to_json`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from trgo_jax.objectives import DEFAULT_PENALTY

from trgo_jax.study.core import integrity


def load_cells(root: Path, phase: str = "target", skipped: list | None = None) -> list[dict]:
    """Finished cells of a run folder: info fields, history arrays, final X, F and metrics.

    A folder without any ``.npz`` (a committed results folder keeps only the ``.json``) is read
    from the JSON files, which hold the final population's objectives and the metrics the report
    needs (``final``; cells written before it was recorded cannot be read so). ``X`` is then
    None. Where ``.npz`` files exist, a JSON without one is a cell whose writing was cut off
    (the ``.npz`` comes last and marks it finished) and is left out.

    Every file read is verified first (trgo_jax.study.core.integrity); one that fails is left out,
    and (path relative to ``root``, why: "fails its checksum ...") is appended to ``skipped``."""
    root = Path(root)
    folder = root / ("source" if phase == "source" else "cells")
    skipped = [] if skipped is None else skipped

    def usable(path: Path) -> bool:
        problem = integrity.verify(path, record=False)
        if problem is not None:
            skipped.append((str(path.relative_to(root)), problem))
        return problem is None

    cells = {}
    npz = sorted(folder.glob("*.npz"))
    for path in npz:
        if not usable(path):
            continue
        with np.load(path) as z:
            c = json.loads(str(z["info"]))
            c["history"] = {k[5:]: z[k] for k in z.files if k.startswith("hist_") and k != "hist_F"}
            c["X"], c["F"] = z["X"], z["F"]
            c["pop"] = {k[4:]: z[k] for k in z.files if k.startswith("pop_") and not k.startswith("pop_s_")}
        cells[path.stem] = c
    old = []
    json_only = [] if npz else sorted(folder.glob("*.json"))
    for path in json_only:
        if not usable(path):
            continue
        c = json.loads(path.read_text())
        final = c.pop("final", None)
        if final is None:  # a JSON summary from before `final` was written: not enough for a report
            old.append(path.name)
            continue
        c["history"] = {k: np.asarray(v) for k, v in c["history"].items()}
        c["X"] = None
        c["F"], c["pop"] = final_from_json(final)
        cells[path.stem] = c
    if old:
        raise ValueError(f"{len(old)} result(s) in {folder} ({old[0]}, ...) have neither their .npz nor the final "
                         "population in their JSON (written before the JSON kept it): the report cannot be "
                         "rebuilt from them, and the one there is kept")
    return [cells[k] for k in sorted(cells)]


# the final population's per-individual metrics a cell's JSON keeps for the report (load_cells)
FINAL_METRICS = ("fell", "reversed", "wv")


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


def groups(cells: list[dict]) -> dict[tuple[str, str], dict[str, dict[int, dict]]]:
    """(terrain, algorithm) -> strategy -> seed -> cell, every level in sorted order."""
    out: dict = {}
    for c in sorted(cells, key=lambda c: (c["terrain"], c["algorithm"], c["strategy"], c["seed"])):
        out.setdefault((c["terrain"], c["algorithm"]), {}).setdefault(c["strategy"], {})[c["seed"]] = c
    return out


def value_at_evals(history: dict, key: str, budget: float) -> float:
    """history[key] at the last generation whose cumulative evaluations are <= budget (NaN if
    even the initial population cost more)."""
    ok = np.flatnonzero(np.asarray(history["evals"]) <= budget)
    return float(np.asarray(history[key])[ok[-1]]) if ok.size else math.nan


def final_stats(cell: dict, penalty: float | None = None) -> dict:
    """Last-generation numbers of one cell."""
    h = cell["history"]
    F = np.asarray(cell["F"], np.float64)
    ok = ~(np.asarray(cell["pop"]["fell"], bool) | np.asarray(cell["pop"]["reversed"], bool))
    if penalty is not None:
        ok &= F[:, 0] < penalty
    wv = np.asarray(cell["pop"]["wv"], np.float64)
    return {
        "generations": int(h["gen"][-1]),
        "evals": int(h["evals"][-1]),
        "wall_s": float(h["wall_s"][-1]),
        "init_evals": int(cell["init_evals"]),
        "init_wall_s": float(cell["init_wall_s"]),
        "f1_mean": float(h["f1_mean"][-1]),
        "f2_mean": float(h["f2_mean"][-1]),
        "hv": float(h["hv"][-1]),
        "success_rate": float(h["success_rate"][-1]),
        "walking_fraction": float(ok.mean()),
        "f1_mean_walking": float(F[ok, 0].mean()) if ok.any() else math.nan,
        "f2_mean_walking": float(F[ok, 1].mean()) if ok.any() else math.nan,
        "best_wv": float(np.nanmax(wv)) if np.isfinite(wv).any() else math.nan,
    }




def penalty_of(results: list[dict]) -> float:
    """The failure penalty the results were computed with (recorded in every cell); the
    evaluator's default for results that do not record it. Results with different penalties
    cannot be summarised together."""
    values = {float(r.get("penalty", DEFAULT_PENALTY)) for r in results} or {DEFAULT_PENALTY}
    if len(values) > 1:
        raise ValueError(f"the results were computed with different failure penalties {sorted(values)}; "
                         "report them separately")
    return values.pop()
