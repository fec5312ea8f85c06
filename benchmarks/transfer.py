"""Transfer module report: TCA against its float64 reference on the current device, and the three
initial-population strategies on the analytic shifted-ZDT1 transfer problem (known answer).

    python -m benchmarks.transfer                       # CPU: TCA check + analytic report (minutes)
    python -m benchmarks.transfer --sections tca        # GPU check of TCA only
    python -m benchmarks.transfer --jittable            # es inner solver as one compiled loop
    python -m benchmarks.transfer --sections sim --terrain E1   # smoke run on the simulator

``tca``: random data of the paper's sizes (m = n = 100 samples, d = 20), fitted with
``trgo_jax.transfer.tca`` on the default device (float64 via ``jax.enable_x64``), compared with
``scipy.linalg.eig((KLK + mu I)^-1 KHK)``: max relative error of the leading eigenvalues and max
principal angle between the subspaces; compile and steady fit times.

``analytic``: ``ShiftedZDT1``, source optimal set at x_i = 0.1, target at x_i = 0.5, ``--n-var``
variables. POP_S = ``--m`` points of the source optimal set; population ``--n``. For each seed:
hypervolume (reference point ``(1.1, 6)``), simulations and wall time per strategy, and, for
honesty about cost, ``random@budget``: as many random samples as ``trgo/es`` spent, best ``n`` by
non-dominated sorting.

``sim``: source population = random tripod samples evaluated on E0 (a stand-in for an evolved
POP_S), target ``--terrain``; reports the three strategies' simulations, wall time and success.

Writes ``OUT.json`` and ``OUT.md``, each section as it finishes (default
``runs/benchmarks/transfer-<device>``; the committed results under ``benchmarks/results/`` only
when ``--out`` names them).
"""

from __future__ import annotations

import argparse
import json
import re
import time

import jax
import numpy as np
import scipy.linalg as sl

from benchmarks._out import Results, out_path
from trgo_jax.moea import hypervolume
from trgo_jax.transfer import best_by_nds, initial_population, tca
from trgo_jax.transfer.analytic import ShiftedZDT1

REF = np.array([1.1, 6.0])


def device_name() -> str:
    from benchmarks.throughput import device_name as name

    return name()


def reference_tca(Zs, Zt, dim, mu, gamma):
    Z = np.vstack([Zs, Zt])
    S = (Z - Z.mean(0)) / Z.std(0)
    K = np.exp(-gamma * ((S[:, None] - S[None]) ** 2).sum(-1))
    m, n = len(Zs), len(Zt)
    e = np.concatenate([np.full(m, 1 / m), np.full(n, -1 / n)])
    L = np.outer(e, e)
    H = np.eye(m + n) - 1.0 / (m + n)
    w, V = sl.eig(np.linalg.solve(K @ L @ K + mu * np.eye(m + n), K @ H @ K))
    order = np.argsort(-w.real)[:dim]
    return w.real[order], V.real[:, order]


def section_tca(repeat: int = 5) -> dict:
    rng = np.random.default_rng(0)
    Zs = rng.lognormal(size=(100, 2))
    Zt = rng.lognormal(size=(100, 2)) * 1.5 + 0.3
    t0 = time.perf_counter()
    fit = tca(Zs, Zt, dim=20)
    jax.block_until_ready(fit.W)
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        jax.block_until_ready(tca(Zs, Zt, dim=20).W)
        times.append(time.perf_counter() - t0)
    w, V = reference_tca(Zs, Zt, 20, 0.5, 1.0)
    lam = np.asarray(fit.eigenvalues)
    return {
        "device": str(fit.W.devices().pop()),
        "dtype": str(fit.W.dtype),
        "m": 100, "n": 100, "dim": 20,
        "eig_rel_err_max": float(np.max(np.abs(lam - w) / np.abs(w))),
        "principal_angle_max": float(np.max(sl.subspace_angles(V, np.asarray(fit.W)))),
        "first_call_s": first,
        "fit_s": float(np.median(times)),
    }


def section_analytic(n_var, m, n, seeds, es_pop, es_gens, jittable) -> dict:
    src = ShiftedZDT1(0.1, n_var=n_var)
    Xs = src.optimal_set(np.linspace(0.0, 1.0, m))
    Fs, _ = src(Xs)
    sample = lambda k, c: np.asarray(jax.random.uniform(k, (c, n_var)), np.float64)
    cases = [("random", None), ("platdata", None), ("trgo", "nearest"), ("trgo", "surrogate"), ("trgo", "es")]
    opts = {"es": dict(population_size=es_pop, generations=es_gens, std_init=0.2), "surrogate": None, "nearest": None}
    rows = []
    for seed in range(seeds):
        for strategy, solver in cases:
            ev = ShiftedZDT1(0.5, n_var=n_var, jittable=jittable)
            P = initial_population(strategy, jax.random.key(seed), ev, n, X_source=Xs, F_source=Fs,
                                   n_source=m, sample_fn=sample, solver=solver or "es",
                                   solver_options=opts.get(solver), dim=20)
            name = strategy if solver is None else f"trgo/{solver}"
            gap = None
            if "gigp" in P.info:
                gap = float(np.mean(np.abs(P.info["gigp"].X[:, 1:] - 0.5)))
            rows.append({"strategy": name, "seed": seed, "hv": float(hypervolume(P.F, REF)),
                         "n_evals": P.n_evals, "wall_s": P.wall_s, "breakdown": P.breakdown,
                         "transferred_dist_to_optimal_set": gap})
            if name == "trgo/es":  # random sampling with the same number of simulations
                t0 = time.perf_counter()
                ev2 = ShiftedZDT1(0.5, n_var=n_var)
                X = sample(jax.random.key(1000 + seed), P.n_evals)
                F, _ = ev2(X)
                Fb = F[best_by_nds(F, n)]
                rows.append({"strategy": "random@budget", "seed": seed, "hv": float(hypervolume(Fb, REF)),
                             "n_evals": ev2.n_evals, "wall_s": time.perf_counter() - t0, "breakdown": {},
                             "transferred_dist_to_optimal_set": None})
    return {"n_var": n_var, "m": m, "n": n, "seeds": seeds, "es": opts["es"], "jittable": jittable,
            "source_dist_to_target_optimal_set": 0.4, "rows": rows}


def section_sim(terrain: str, n: int, m: int, episode_s: float, backend: str, es_pop: int, es_gens: int) -> dict:
    from trgo_jax.robots import hexapod
    from trgo_jax.sim import make_evaluator

    src = make_evaluator("E0", backend=backend, episode_s=episode_s)
    tgt = make_evaluator(terrain, backend=backend, episode_s=episode_s)
    Xsrc = hexapod.sample(jax.random.key(100), 2 * m)
    Fsrc, _ = src(Xsrc)
    rows = []
    for strategy, solver in [("random", None), ("platdata", None), ("trgo", "nearest"), ("trgo", "surrogate"), ("trgo", "es")]:
        P = initial_population(strategy, jax.random.key(0), tgt, n, X_source=Xsrc, F_source=Fsrc, n_source=m,
                               solver=solver or "es", dim=min(20, m),
                               solver_options=dict(population_size=es_pop, generations=es_gens) if solver == "es" else None)
        ok = ~(P.metrics["fell"] | P.metrics["reversed"])
        rows.append({"strategy": strategy if solver is None else f"trgo/{solver}", "n_evals": P.n_evals,
                     "wall_s": P.wall_s, "breakdown": P.breakdown, "valid": int(ok.sum()),
                     "success": int(np.sum(P.metrics.get("success", np.zeros(n, bool)))),
                     "mean_f1_valid": float(P.F[ok, 0].mean()) if ok.any() else None,
                     "mean_f2_valid": float(P.F[ok, 1].mean()) if ok.any() else None})
    return {"terrain": terrain, "backend": tgt.backend, "episode_s": episode_s, "n": n, "m": m, "rows": rows}


def markdown(out: dict) -> str:
    lines = [f"# Transfer report ({out['device']})", "", f"Command: `{out['command']}`", ""]
    if "tca" in out:
        t = out["tca"]
        lines += ["## TCA vs float64 reference (m = n = 100, d = 20)", "",
                  "| device | dtype | max rel. eig. error | max principal angle | first call (s) | fit (s) |",
                  "| --- | --- | --- | --- | --- | --- |",
                  f"| {t['device']} | {t['dtype']} | {t['eig_rel_err_max']:.2e} | {t['principal_angle_max']:.2e} "
                  f"| {t['first_call_s']:.2f} | {t['fit_s']:.4f} |", ""]
    if "analytic" in out:
        a = out["analytic"]
        lines += [f"## Shifted ZDT1 ({a['n_var']} variables, POP_S = {a['m']}, N = {a['n']}, {a['seeds']} seeds, "
                  f"es {a['es']['population_size']}x{a['es']['generations']} per point, jittable={a['jittable']})", "",
                  "Hypervolume w.r.t. (1.1, 6); the true front's is 6.26. Source gaits are 0.4 from the target's "
                  "optimal set.", "",
                  "| strategy | HV median [min, max] | simulations | wall s (median) | transferred gaits' distance to optimal set |",
                  "| --- | --- | --- | --- | --- |"]
        for s in dict.fromkeys(r["strategy"] for r in a["rows"]):
            rs = [r for r in a["rows"] if r["strategy"] == s]
            hv = [r["hv"] for r in rs]
            dist = [r["transferred_dist_to_optimal_set"] for r in rs if r["transferred_dist_to_optimal_set"] is not None]
            lines.append(f"| {s} | {np.median(hv):.3f} [{min(hv):.3f}, {max(hv):.3f}] | {rs[0]['n_evals']} "
                         f"| {np.median([r['wall_s'] for r in rs]):.2f} | {np.median(dist):.3f} |" if dist else
                         f"| {s} | {np.median(hv):.3f} [{min(hv):.3f}, {max(hv):.3f}] | {rs[0]['n_evals']} "
                         f"| {np.median([r['wall_s'] for r in rs]):.2f} | |")
        lines.append("")
    if "sim" in out:
        s = out["sim"]
        lines += [f"## Simulator smoke run: E0 -> {s['terrain']} ({s['backend']}, {s['episode_s']} s episodes, "
                  f"N = {s['n']}, POP_S = {s['m']} random E0 gaits)", "",
                  "| strategy | simulations | wall s | valid | success | mean f1 (valid) | mean f2 (valid) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in s["rows"]:
            f1 = "" if r["mean_f1_valid"] is None else f"{r['mean_f1_valid']:.2f}"
            f2 = "" if r["mean_f2_valid"] is None else f"{r['mean_f2_valid']:.3f}"
            lines.append(f"| {r['strategy']} | {r['n_evals']} | {r['wall_s']:.1f} | {r['valid']} | {r['success']} | {f1} | {f2} |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sections", default="tca,analytic", help="comma list of tca, analytic, sim")
    p.add_argument("--n-var", type=int, default=10)
    p.add_argument("--m", type=int, default=100)
    p.add_argument("--n", type=int, default=200)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--es-pop", type=int, default=8)
    p.add_argument("--es-gens", type=int, default=10)
    p.add_argument("--jittable", action="store_true", help="es inner solver through the evaluator's .fn")
    p.add_argument("--terrain", default="E1")
    p.add_argument("--backend", default="auto")
    p.add_argument("--episode-s", type=float, default=2.0)
    p.add_argument("--sim-n", type=int, default=40)
    p.add_argument("--sim-m", type=int, default=20)
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    out = {"device": device_name(), "command": "python -m benchmarks.transfer " + " ".join(argv or __import__("sys").argv[1:])}
    slug = re.sub(r"[^A-Za-z0-9]+", "-", out["device"]).strip("-").lower()
    res = Results(out_path(args.out, f"transfer-{slug}"), out, markdown)
    if "tca" in sections:
        out["tca"] = section_tca()
        print(json.dumps(out["tca"], indent=1))
        res.save()
    if "analytic" in sections:
        out["analytic"] = section_analytic(args.n_var, args.m, args.n, args.seeds, args.es_pop, args.es_gens, args.jittable)
        res.save()
    if "sim" in sections:
        out["sim"] = section_sim(args.terrain, args.sim_n, args.sim_m, args.episode_s, args.backend, args.es_pop, args.es_gens)
    res.done()


if __name__ == "__main__":
    main()
