"""The machine a benchmark ran on, as recorded in its result files."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import jax


def device_name() -> str:
    """CPU model and core count, or the accelerator's kind and count."""
    d = jax.devices()[0]
    if d.platform == "cpu":
        cpu = platform.processor() or "cpu"
        try:
            for line in Path("/proc/cpuinfo").read_text().splitlines():
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
        except OSError:
            pass
        return f"{cpu} ({os.cpu_count()} cores)"
    return f"{d.device_kind} x{len(jax.devices())}"
