"""Provenance: which code, on which machine, with which physics computed a result.

Every cell records the git commit of the code (``code_version``), the machine (``machine_name``)
and its physics (``simulation_of``) per segment of generations, so that a run folder resumed or
grown across machines or code changes shows it in its report.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (else what ``platform`` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "cpu"


def code_version() -> str:
    """The git commit of the code that computes (+dirty if trgo_jax/, terrains/ or experiments/
    have uncommitted changes; or $TRGO_CODE_VERSION, for a copy of the code without its git
    history), recorded in every cell; "unknown" outside a checkout."""
    import subprocess

    if os.environ.get("TRGO_CODE_VERSION"):
        return os.environ["TRGO_CODE_VERSION"]
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "trgo_jax", "terrains",
                                "experiments"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def machine_name() -> str:
    """Where cells are computed: the CPU (native physics runs there) and JAX's accelerator, if any."""
    import jax

    name = f"{cpu_model()} ({os.cpu_count()} cores)"
    devs = [d for d in jax.devices() if d.platform != "cpu"]
    return name + (f", {devs[0].device_kind} x{len(devs)}" if devs else "")


def host_description() -> str:
    """The machine a report is written on: CPU, cores and Python (a report computes with numpy
    and scipy alone; which machine computed the cells is in the cells)."""
    return f"{cpu_model()}, {os.cpu_count()} logical cores; Python {platform.python_version()}"


def simulation_of(ev) -> dict:
    """What a cell records of its physics: backend, MJX implementation, solver, robot and which
    geoms carried the terrain contact (``collider``: the robot's own or sphere proxies)."""
    return {"backend": str(ev.backend), "solver": ":".join(str(v) for v in getattr(ev, "solver", ())),
            "impl": str(getattr(ev, "impl", "jax")), "robot": ev.robot.name,
            "collider": str(getattr(ev, "collider", "exact"))}


def provenance(result, field: str) -> list[str]:
    """The `field` ("machine" or "code") of every part of a result (a
    `trgo_jax.study.core.cell.Cell`): one per segment of generations (a unit resumed on another
    machine or by other code has several), else the result's own; "not recorded" where a part
    did not record it."""
    segments = result.segments
    values = [seg.get(field) for seg in segments] if segments else [getattr(result, field)]
    return sorted({v if v else "not recorded" for v in values})


def computed_on(results) -> str:
    """The machines the results name, each with its count of cells and source runs; a result
    whose generations ran on several machines counts under all of them, joined by ' + '."""
    counts: dict[str, int] = {}
    for r in results:
        m = " + ".join(provenance(r, "machine"))
        counts[m] = counts.get(m, 0) + 1
    return "; ".join(f"{m} ({n})" for m, n in sorted(counts.items())) or "nothing yet"
