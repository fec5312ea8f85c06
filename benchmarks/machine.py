"""The machine a benchmark ran on, as recorded in its result files."""

from __future__ import annotations

import os

import jax

from trgo_jax.study.core.provenance import cpu_model  # noqa: F401 - benchmarks name it from here


def device_name() -> str:
    """CPU model and core count, or the accelerator's kind and count."""
    d = jax.devices()[0]
    if d.platform == "cpu":
        return f"{cpu_model()} ({os.cpu_count()} cores)"
    return f"{d.device_kind} x{len(jax.devices())}"
