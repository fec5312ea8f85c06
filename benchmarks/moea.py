"""Algorithm-step timings: the NSGA-II survival step and whole generations, against pymoo 0.6.2.

    python -m benchmarks.moea                         # N = 200, 1000: about a minute on 2 CPU cores
    python -m benchmarks.moea --sizes 200,1000,5000 --repeat 10 --out benchmarks/results/moea-cpu
    python -m benchmarks.moea --sizes 200,1000,5000,20000 --no-pymoo    # on a GPU

Survival step: (mu + lambda) survival of NSGA-II on 2N merged points, i.e. non-dominated rank
(peeling stops once N are ranked) + crowding distance + truncation to N. Ours: the jitted
`operators.survival_rank_crowding`; pymoo: `RankAndCrowding().do(problem, pop, n_survive=N)`
(its compiled non-dominated sort). Both get the same data: ZDT1 objectives of 2N uniform random
points (30 variables), the merged population of an early generation.

Whole generation on ZDT1 (30 variables, population N): ours, one jitted
`driver.generation(algo, ZDT1)` step (ask + evaluate + tell) for NSGA-II, RM-MEDA and MOPSO;
pymoo, one `NSGA2(pop_size=N).next()` (its defaults, duplicate elimination included), started
from a population evolved for 5 generations.

Times are medians of --repeat calls after a warm-up call (compile time reported separately).
Writes OUT.json and OUT.md, each row as it finishes (default runs/benchmarks/moea-<cpu|gpu>;
the committed tables under benchmarks/results/ only when --out names them). The pymoo rows need
the bench extra (pip install -e ".[bench]").
"""

from __future__ import annotations

import os
import time

import jax
import jax.numpy as jnp
import numpy as np

from benchmarks._out import Results, algorithm_args, out_path
from benchmarks.machine import device_name
from trgo_jax import problems
from trgo_jax.moea import ALGORITHMS, generation
from trgo_jax.moea.operators import survival_rank_crowding

ZDT1 = problems.zdt1()


def timed(fn, repeat: int) -> tuple[float, float]:
    """(first call s, median of `repeat` further calls s); fn returns something blockable."""
    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        ts.append(time.perf_counter() - t0)
    return first, float(np.median(ts))


def data(n: int, seed: int = 0) -> np.ndarray:
    X = np.random.default_rng(seed).random((2 * n, ZDT1.n_var)).astype(np.float32)
    return np.asarray(ZDT1(jnp.asarray(X)), np.float64)


def survival_ours(F: np.ndarray, repeat: int) -> dict:
    n = F.shape[0] // 2
    Fj = jnp.asarray(F, jnp.float32)
    f = jax.jit(survival_rank_crowding, static_argnames="n_survive")
    first, t = timed(lambda: f(Fj, n_survive=n), repeat)
    return {"s": t, "compile_s": first - t}


def survival_pymoo(F: np.ndarray, repeat: int) -> dict:
    from pymoo.core.population import Population
    from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
    from pymoo.problems import get_problem

    n = F.shape[0] // 2
    problem, surv = get_problem("zdt1"), RankAndCrowding()

    def call():
        return surv.do(problem, Population.new(F=F), n_survive=n, random_state=np.random.default_rng(0))

    _, t = timed(call, repeat)
    return {"s": t}


def generation_ours(name: str, n: int, repeat: int) -> dict:
    algo = ALGORITHMS[name]()
    X0 = jax.random.uniform(jax.random.key(0), (n, ZDT1.n_var))
    state = jax.jit(algo.init)(jax.random.key(1), X0, ZDT1.fn(X0))
    step = jax.jit(generation(algo, ZDT1.fn))
    for k in jax.random.split(jax.random.key(2), 5):  # leave the random initial population
        state, _ = step(state, k)
    key = jax.random.key(3)
    return {"s": timed(lambda: step(state, key), repeat)[1]}


def generation_pymoo(n: int, repeat: int) -> dict:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.problems import get_problem

    algo = NSGA2(pop_size=n)
    algo.setup(get_problem("zdt1"), termination=("n_gen", 10**9), seed=0, verbose=False)
    for _ in range(6):
        algo.next()
    _, t = timed(lambda: algo.next(), repeat)
    return {"s": t}


def to_markdown(res: dict) -> str:
    lines = [f"# MOEA step timings on {res['device']}", "",
             f"Command: `{res['command']}`. Median of {res['repeat']} calls after a warm-up; "
             f"load average at start {res['loadavg']}.", "",
             "## NSGA-II survival step (rank + crowding + truncation of 2N to N)", "",
             "| N | ours (ms) | pymoo 0.6.2 (ms) | speed-up |", "| --- | --- | --- | --- |"]
    for r in res["survival"]:
        p = r.get("pymoo_s")
        lines.append(f"| {r['n']} | {1e3 * r['ours_s']:.2f} | "
                     f"{'-' if p is None else f'{1e3 * p:.2f}'} | "
                     f"{'-' if p is None else '%.1fx' % (p / r['ours_s'])} |")
    lines += ["", "## One whole generation on ZDT1 (ask + evaluate + tell)", "",
              "| N | NSGA-II (ms) | RM-MEDA (ms) | MOPSO (ms) | pymoo NSGA2 (ms) | NSGA-II speed-up |",
              "| --- | --- | --- | --- | --- | --- |"]
    for r in res["generation"]:
        p = r.get("pymoo_s")
        cell = lambda k: f"{1e3 * r[k]:.2f}" if k in r else "-"  # noqa: E731
        lines.append(f"| {r['n']} | {cell('nsga2_s')} | {cell('rmmeda_s')} | {cell('mopso_s')} | "
                     f"{'-' if p is None else f'{1e3 * p:.2f}'} | "
                     f"{'-' if p is None else '%.1fx' % (p / r['nsga2_s'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    args = algorithm_args(__doc__, "moea-<platform>", argv, sizes=dict(default="200,1000"),
                          repeat=dict(type=int, default=5))
    plat = jax.devices()[0].platform
    res = Results(out_path(args.out, f"moea-{plat}"), {
        "device": device_name(), "platform": plat, "jax": jax.__version__, "repeat": args.repeat,
        "command": " ".join(["python -m benchmarks.moea", *(argv or [])]),
        "loadavg": " ".join(f"{x:.1f}" for x in os.getloadavg()), "survival": [], "generation": []}, to_markdown)
    for n in map(int, args.sizes.split(",")):
        rep = args.repeat if n <= 5000 else max(3, args.repeat // 3)
        F = data(n)
        r = survival_ours(F, rep)
        row = {"n": n, "ours_s": r["s"], "ours_compile_s": r["compile_s"]}
        if not args.no_pymoo:
            row["pymoo_s"] = survival_pymoo(F, rep)["s"]
        res.add("survival", row)
        print("survival", row, flush=True)
        row = {"n": n}
        for name in args.algorithms.split(","):
            row[f"{name}_s"] = generation_ours(name, n, max(2, rep // 2) if name == "rmmeda" else rep)["s"]
        if not args.no_pymoo:
            row["pymoo_s"] = generation_pymoo(n, max(2, rep // 2))["s"]
        res.add("generation", row)
        print("generation", row, flush=True)
    res.done()


if __name__ == "__main__":
    import sys
    main(sys.argv[1:])
