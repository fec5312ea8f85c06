"""Solution quality of the three algorithms on the analytic problems, over seeds, against pymoo.

    python -m benchmarks.quality                     # ZDT1, 2 seeds: about a minute on 2 CPU cores
    python -m benchmarks.quality --problems zdt1,zdt2,zdt3,zdt6,dtlz2 --seeds 5 --out benchmarks/results/quality

Protocol (the reference setting of docs/moea.md): population 100, 25 000 evaluations (the initial 100 + 249 generations of
100), ZDT with 30 variables, DTLZ2 with 12 variables and 3 objectives, uniform random initial
populations, seeds 0..S-1. Each (algorithm, problem) is one compiled `driver.run`, vmapped over
the seeds. Indicators (ours, in JAX) on the non-dominated members of the final population: IGD
against the problem's front sampled as pymoo samples it (100 points for ZDT, 136 for DTLZ2) and
hypervolume w.r.t. (1.1, ..., 1.1). The pymoo 0.6.2 baseline (`--no-pymoo` to skip) is its NSGA2
with its defaults (SBX eta 15, PM eta 20, duplicate elimination), pop_size 100, 250 generations,
seeds 0..S-1, measured with the same indicator code; it needs the bench extra (pip install -e
".[bench]"). Writes OUT.json and OUT.md, each row as it finishes (default
runs/benchmarks/quality; the committed table under benchmarks/results/ only when --out names it).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from benchmarks._out import Results, algorithm_args, out_path
from trgo_jax import problems
from trgo_jax.moea import ALGORITHMS, hypervolume, igd, non_dominated_mask, run

POP, EVALS = 100, 25_000
GENERATIONS = EVALS // POP - 1


def _indicators(F, prob):
    F = jnp.asarray(F, jnp.float32)
    nd = non_dominated_mask(F)
    return (float(igd(F, prob.pareto_front(), mask=nd)),
            float(hypervolume(F, jnp.asarray(prob.hv_ref), mask=nd)))


def run_ours(name: str, prob, seeds: int) -> dict:
    algo = ALGORITHMS[name](generations=GENERATIONS) if name == "mopso" else ALGORITHMS[name]()

    def one(key):
        k0, k1 = jax.random.split(key)
        X0 = jax.random.uniform(k0, (POP, prob.n_var))
        state, _ = run(algo, k1, prob.fn, X0, prob.fn(X0), GENERATIONS)
        return algo.population(state)[1], state.n_evals

    f = jax.jit(jax.vmap(one))
    keys = jax.vmap(jax.random.key)(jnp.arange(seeds))
    t0 = time.perf_counter()
    compiled = f.lower(keys).compile()
    t1 = time.perf_counter()
    F, n_evals = jax.block_until_ready(compiled(keys))
    t2 = time.perf_counter()
    assert int(n_evals[0]) == EVALS
    vals = [_indicators(F[s], prob) for s in range(seeds)]
    return {"igd": [v[0] for v in vals], "hv": [v[1] for v in vals], "evaluations": EVALS,
            "compile_s": t1 - t0, "run_s_all_seeds": t2 - t1}


def run_pymoo(prob, seeds: int) -> dict:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    kw = {"n_var": prob.n_var, "n_obj": prob.n_obj} if prob.name == "dtlz2" else {"n_var": prob.n_var}
    p = get_problem(prob.name, **kw)
    vals, t0 = [], time.perf_counter()
    for s in range(seeds):
        res = minimize(p, NSGA2(pop_size=POP), ("n_gen", EVALS // POP), seed=s, verbose=False)
        vals.append(_indicators(res.pop.get("F"), prob))
    return {"igd": [v[0] for v in vals], "hv": [v[1] for v in vals], "evaluations": EVALS,
            "run_s_all_seeds": time.perf_counter() - t0}


def _stats(x):
    return float(np.mean(x)), float(np.std(x))


def to_markdown(results: dict) -> str:
    lines = [f"# Solution quality: population {POP}, {EVALS} evaluations, {results['seeds']} seeds",
             "", f"Device: {results['device']}. Command: `{results['command']}`.", "",
             "IGD and hypervolume (reference point 1.1 in every objective) of the non-dominated "
             "members of the final population, mean ± std over seeds; HV* is the true front's.", "",
             "| problem | algorithm | IGD | HV | HV* | run time, all seeds (s) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for row in results["rows"]:
        gi, hi = _stats(row["igd"]), _stats(row["hv"])
        lines.append(f"| {row['problem']} | {row['algorithm']} | {gi[0]:.4f} ± {gi[1]:.4f} | "
                     f"{hi[0]:.4f} ± {hi[1]:.4f} | {row['hv_front']:.4f} | {row['run_s_all_seeds']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    from benchmarks.machine import device_name

    args = algorithm_args(__doc__, "quality", argv, problems=dict(default="zdt1"), seeds=dict(type=int, default=2),
                          pymoo_rows=lambda a: "nsga2" in a.algorithms.split(","))  # pymoo runs NSGA2 only
    res = Results(out_path(args.out, "quality"), {
        "device": device_name(), "seeds": args.seeds, "population": POP, "evaluations": EVALS,
        "command": " ".join(["python -m benchmarks.quality", *(argv or [])]), "rows": []}, to_markdown)
    for pname in args.problems.split(","):
        prob = problems.get(pname)
        for aname in args.algorithms.split(","):
            if aname != "nsga2" and pname in ("zdt2", "zdt3", "zdt6"):
                continue  # RM-MEDA and MOPSO are measured on ZDT1 and DTLZ2 only
            r = run_ours(aname, prob, args.seeds)
            res.add("rows", {"problem": pname, "algorithm": aname, "hv_front": prob.hv_front, **r})
            print(pname, aname, np.mean(r["igd"]), np.mean(r["hv"]), flush=True)
        if not args.no_pymoo and "nsga2" in args.algorithms.split(","):
            r = run_pymoo(prob, args.seeds)
            res.add("rows", {"problem": pname, "algorithm": "pymoo 0.6.2 NSGA2", "hv_front": prob.hv_front, **r})
            print(pname, "pymoo", np.mean(r["igd"]), np.mean(r["hv"]), flush=True)
    res.done()


if __name__ == "__main__":
    import sys
    main(sys.argv[1:])
