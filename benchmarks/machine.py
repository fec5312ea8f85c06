"""The machine a benchmark ran on, as recorded in its result files."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import jax


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (else what `platform` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "cpu"


def device_name() -> str:
    """CPU model and core count, or the accelerator's kind and count."""
    d = jax.devices()[0]
    if d.platform == "cpu":
        return f"{cpu_model()} ({os.cpu_count()} cores)"
    return f"{d.device_kind} x{len(jax.devices())}"
