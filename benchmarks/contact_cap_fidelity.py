"""Fidelity of MJX's contact cap (``max_contacts``, MJX's ``max_contact_points``) on the CPU.

For N random gaits (5 s episodes) on one terrain: Spearman rank correlation of f1 and f2 of
``mjx`` at the GPU solver 8:16, with 24 contacts (the default: 6 feet x 4 heightfield points),
12 and 8, against C MuJoCo (``native``, 100:50) and against ``mjx`` 8:16 with every contact.

    python -m benchmarks.contact_cap_fidelity E2 128
"""

from __future__ import annotations

import sys
import time

import jax
from scipy.stats import spearmanr

from benchmarks.machine import cpu_model
from trgo_jax import gait
from trgo_jax.sim.evaluator import make_evaluator


def main(argv: list[str]) -> None:
    terrain, n = argv[0], int(argv[1])
    X = gait.sample(jax.random.PRNGKey(1), n)
    ref = make_evaluator(terrain, backend="native", episode_s=5.0)(X)[0]
    print(f"{cpu_model()}; terrain {terrain}, {n} random gaits, 5 s episodes")
    print("| mjx 8:16 | wall (s) | rho f1 / f2 vs native 100:50 | rho f1 / f2 vs mjx 8:16, 24 contacts |")
    print("| --- | ---: | --- | --- |")
    full = None
    for label, phys in (("24 contacts", {}), ("max_contacts=12", {"max_contacts": 12}),
                        ("max_contacts=8", {"max_contacts": 8})):
        t0 = time.perf_counter()
        F = make_evaluator(terrain, backend="mjx", episode_s=5.0, solver_iterations=8, ls_iterations=16,
                           physics=phys)(X)[0]
        full = F if full is None else full
        rho = lambda A: " / ".join(f"{spearmanr(A[:, k], F[:, k]).statistic:.3f}" for k in (0, 1))
        print(f"| {label} | {time.perf_counter() - t0:.0f} | {rho(ref)} | {rho(full)} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
