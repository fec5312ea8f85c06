"""Fidelity of cheaper ``mjx`` settings, measured with ``mjx`` itself (on the CPU).

For N random gaits (5 s episodes) on one terrain: Spearman rank correlation of f1 and f2 of each
``mjx`` setting against C MuJoCo (``native``, 100:50, with the setting's contact model: a
``contact=feet`` setting against feet-only C MuJoCo) and against the first setting listed (the
GPU default before 8:8), and how many gaits' objectives are bit-identical to it. A setting is
``ITER:LS`` with an optional ``benchmarks.throughput`` variant, e.g. ``8:16,max_contacts=12``, and
each row names the collider it resolved to (``collider=proxies``: MJX-JAX's default).
Unlike ``benchmarks.throughput --fidelity`` (C MuJoCo, whose solver stops at convergence), this
sees MJX's fixed iteration counts.

    python -m benchmarks.mjx_fidelity E2 128 --settings "8:16;8:16,max_contacts=12;8:8;8:4"
    python -m benchmarks.mjx_fidelity E2 2048 --settings "8:8;100:50,impl=warp" --repeat-check
    python -m benchmarks.mjx_fidelity E2 256 --settings "8:8,collider=proxies;native,collider=proxies"

A setting ``native,...`` is C MuJoCo at its default solver with that variant (the proxies' geometry
alone, without MJX's numerics). The reference is always the setting's contact model with the
robot's exact geoms (C MuJoCo's default collider).

``--repeat-check`` evaluates each setting a second time and reports how the two evaluations agree:
rows bit-identical, rank correlation, and the median and largest relative change of f1 / f2 (a
reproducible seed needs deterministic physics: on a GPU, atomics may not be). XLA's deterministic
GPU kernels are one environment variable away, so compare in two processes:

    XLA_FLAGS=--xla_gpu_deterministic_ops=true python -m benchmarks.mjx_fidelity E2 2048 --settings 8:8 --repeat-check
"""

from __future__ import annotations

import argparse
import os
import time

import jax
import numpy as np
from scipy.stats import spearmanr

from benchmarks.machine import cpu_model
from benchmarks.throughput import parse_variant
from trgo_jax.robots import hexapod
from trgo_jax.sim.evaluator import make_evaluator


def parse_setting(text: str) -> tuple[int | None, int | None, dict]:
    """``"8:16,max_contacts=12"`` -> (8, 16, make_evaluator kwargs of the variant);
    ``"native,collider=proxies"`` -> (None, None, kwargs): C MuJoCo at its default solver."""
    head, _, variant = text.strip().partition(",")
    if head == "native":
        return None, None, parse_variant(variant)[1]
    it, ls = (int(v) for v in head.split(":"))
    return it, ls, parse_variant(variant)[1]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("terrain")
    p.add_argument("n", type=int)
    p.add_argument("--settings", default="8:16;8:16,max_contacts=12;8:16,max_contacts=8")
    p.add_argument("--repeat-check", action="store_true", help="evaluate each setting twice and compare")
    args = p.parse_args(argv)
    X = hexapod.sample(jax.random.PRNGKey(1), args.n)
    refs: dict[str, np.ndarray] = {}

    def reference(kw: dict) -> np.ndarray:
        """C MuJoCo at 100:50 on the same model: the setting's contact model (whole body or feet)."""
        contact = kw.get("physics", {}).get("contact", "body")
        if contact not in refs:
            physics = {} if contact == "body" else {"contact": contact}
            refs[contact] = make_evaluator(args.terrain, backend="native", episode_s=5.0, physics=physics)(X)[0]
        return refs[contact]
    dev = ", ".join(sorted({d.device_kind for d in jax.devices()}))
    print(f"{cpu_model()} ({dev}); terrain {args.terrain}, {args.n} random gaits, 5 s episodes")
    if os.environ.get("XLA_FLAGS"):
        print(f"XLA_FLAGS={os.environ['XLA_FLAGS']}")
    extra = (" second evaluation: rows identical | rho f1 / f2 | relative change of f1 / f2, median | largest |"
             if args.repeat_check else "")
    print("| mjx setting | wall (s) | rho f1 / f2 vs native 100:50 | rho f1 / f2 vs the first setting | "
          "rows identical to the first |" + extra)
    print("| --- | ---: | --- | --- | ---: |" + (" ---: | --- | --- | --- |" if extra else ""))
    first = None
    for text in args.settings.split(";"):
        it, ls, kw = parse_setting(text)
        t0 = time.perf_counter()
        ev = make_evaluator(args.terrain, backend="mjx" if it else "native", episode_s=5.0, solver_iterations=it,
                            ls_iterations=ls, **kw)
        F = ev(X)[0]
        wall = time.perf_counter() - t0
        rho = lambda A: " / ".join(f"{spearmanr(A[:, k], F[:, k]).statistic:.3f}" for k in (0, 1))
        again = repeat_columns(F, ev(X)[0], rho) if args.repeat_check else ""
        first = F if first is None else first
        same = int(np.all(F == first, axis=1).sum())
        label = text if "impl=" in text or ev.backend == "native" else f"{text},impl={ev.impl}"  # 'auto' resolved
        label += "" if "collider=" in text else f",collider={ev.collider}"
        print(f"| {label} | {wall:.0f} | {rho(reference(kw))} | {rho(first)} | {same} of {args.n} |{again}", flush=True)


def repeat_columns(F: np.ndarray, G: np.ndarray, rho) -> str:
    """Table cells comparing a second evaluation ``G`` of the same gaits with the first ``F``."""
    rel = np.abs(G - F) / np.maximum(np.abs(F), 1e-12)
    cell = lambda q: " / ".join(f"{q(rel[:, k]):.1e}" for k in (0, 1))
    same = int(np.all(G == F, axis=1).sum())
    return f" {same} of {len(F)} | {rho(G)} | {cell(np.median)} | {cell(np.max)} |"


if __name__ == "__main__":
    main()
