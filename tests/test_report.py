"""Table III statistics, summary CSV and report of trgo_jax.study (report, speedup, results) on hand-built histories."""

import csv
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trgo_jax.study.analyse import paper as pt
from trgo_jax.study.core import provenance
from trgo_jax.study.analyse import report, results, speedup, tables
from trgo_jax.study.core import cell
from trgo_jax.study.core.cell import Cell
from trgo_jax.study.core.schema import PAPER_STRATEGIES


def _hist(f1, f2, evals0=10, per_gen=5, wall_per_gen=0.5):
    n = len(f1)
    return {"gen": np.arange(n), "evals": evals0 + per_gen * np.arange(n),
            "wall_s": 1.0 + wall_per_gen * np.arange(n), "f1_mean": np.asarray(f1, float),
            "f2_mean": np.asarray(f2, float), "hv": np.linspace(0, 1, n),
            "success_rate": np.zeros(n)}


def _cell(strategy, seed, f1, f2, evals0=10, terrain="E1", alg="nsga2", **provenance):
    F = np.array([[3.0, 0.5], [2.0, 0.7], [100.0, 100.0]])
    return Cell(terrain=terrain, algorithm=alg, strategy=strategy, seed=seed,
                history=_hist(f1, f2, evals0), F=F, X=np.zeros((3, 54)),
                init_evals=evals0, init_wall_s=1.0, backend="native", **provenance,
                pop={"wv": np.array([0.3, 0.5, -1.0]), "fell": np.array([False, False, True]),
                     "reversed": np.array([False, False, False]), "success": np.array([True, False, False])})


def test_quantile_with_infinities():
    assert tables.quantile([1, 2, 3, 4, 5], 0.5) == 3
    assert tables.quantile([1, 2, 3, 4], 0.5) == 2.5
    assert tables.quantile([1, 2, math.inf, math.inf], 0.5) == math.inf
    assert tables.quantile([1, 2, 3, math.inf], 0.25) == pytest.approx(1.75)
    assert tables.quantile([1, 2, 3, math.inf], 0.75) == math.inf
    assert tables.quantile([math.inf, math.inf], 0.5) == math.inf
    assert tables.quantile([7.0, math.inf], 0.0) == 7.0
    assert math.isnan(tables.quantile([], 0.5))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 50, allow_nan=False), min_size=1, max_size=30), st.floats(0, 50))
def test_first_reach_is_first_generation_at_or_below(vals, bench):
    h = _hist(vals, vals)
    g, ev, wall = results.cost_at(h, results.first_reach(h, "f1_mean", bench))
    below = [i for i, v in enumerate(vals) if v <= bench]
    if not below:
        assert g == ev == wall == math.inf
    else:
        assert g == below[0] and ev == h["evals"][below[0]] and wall == h["wall_s"][below[0]]
        assert all(v > bench for v in vals[:below[0]])


def test_rank_sum_handles_never_reached():
    # Tr-GO reaches in every seed, the other strategy never: the most extreme ranking of 5 vs 5
    p = speedup.rank_sum([100, 120, 90, 110, 105], [math.inf] * 5)
    assert p == pytest.approx(2 / 252, rel=1e-6)  # exact two-sided p of a complete separation
    # a finite but large value ranks below infinity: still a complete separation
    assert speedup.rank_sum([1, 2, 3], [math.inf, math.inf, 1e9]) == pytest.approx(0.1, rel=1e-6)
    assert speedup.rank_sum([math.inf] * 3, [math.inf] * 3) == 1.0
    assert math.isnan(speedup.rank_sum([1], [2]))


def test_table3_per_seed_benchmark_and_speedup():
    # Tr-GO's f1 means fall 10 -> 6 by generation 2 (the benchmark: 6); Random reaches 6 at gen 6,
    # PlatData never. Tr-GO paid 30 evaluations up front, Random 10; 5 per generation.
    cells = []
    for seed in (0, 1, 2):
        cells.append(_cell("trgo", seed, [10, 8, 6, 5, 4, 4, 4], [2, 1.5, 1.0, 1, 1, 1, 1], evals0=30))
        cells.append(_cell("random", seed, [20, 15, 12, 10, 8, 7, 6], [3, 3, 2, 2, 1.2, 0.9, 0.8]))
        cells.append(_cell("platdata", seed, [20, 19, 18, 17, 16, 15, 14], [3] * 7))
    rows = speedup.table3(cells, benchmark_generation=2)
    by = {(r["strategy"], r["objective"]): r for r in rows}
    t, r, p = by[("trgo", "velocity")], by[("random", "velocity")], by[("platdata", "velocity")]
    assert t["benchmark"] == [6.0] * 3 and t["gens"] == [2.0] * 3 and t["evals"] == [40.0] * 3
    assert r["gens"] == [6.0] * 3 and r["evals"] == [40.0] * 3  # 10 + 6 * 5
    assert r["speedup_evals"] == [1.0] * 3
    assert p["evals"] == [math.inf] * 3 and p["speedup_evals"] == [math.inf] * 3
    assert p["p_value"] == pytest.approx(0.1, rel=1e-6)  # 3 vs 3, complete separation
    rs = by[("random", "stability")]
    assert rs["gens"] == [5.0] * 3 and rs["evals"] == [35.0] * 3  # first mean <= 1.0 is 0.9 at gen 5
    assert rs["speedup_evals"] == [pytest.approx(35 / 40)] * 3
    # in generations alone (Tr-GO's 30 up-front evaluations not charged) Random needs 6 / 2 and
    # 5 / 2 as many; PlatData never gets there
    assert r["speedup_gens"] == [3.0] * 3 and rs["speedup_gens"] == [2.5] * 3
    assert p["speedup_gens"] == [math.inf] * 3 and t["speedup_gens"] == [1.0] * 3
    assert r["p_value_gens"] == pytest.approx(0.1, rel=1e-6)  # 6 > 2 in every seed


def test_generations_ratio_when_trgo_starts_at_the_benchmark():
    # Tr-GO's initial population already beats its generation-2 mean (it rises, then falls
    # back): its first reach is generation 0, so a strategy that needs generations is
    # infinitely slower in generations, and one that also starts there is even
    trgo = [5, 7, 6, 6, 6]
    cells = [_cell("trgo", 0, trgo, trgo, evals0=30), _cell("random", 0, [9, 8, 6, 5, 5], [9, 8, 6, 5, 5]),
             _cell("platdata", 0, [4, 4, 4, 4, 4], [4, 4, 4, 4, 4])]
    by = {(r["strategy"], r["objective"]): r for r in speedup.table3(cells, benchmark_generation=2)}
    assert by[("trgo", "velocity")]["gens"] == [0.0]
    assert by[("random", "velocity")]["speedup_gens"] == [math.inf]
    assert by[("platdata", "velocity")]["speedup_gens"] == [1.0]
    assert by[("random", "velocity")]["speedup_evals"] == [pytest.approx(20 / 30)]  # 10 + 2 * 5 vs 30


def test_computed_on_and_code_count_every_segment():
    one = _cell("trgo", 0, [1.0], [1.0], machine="A", code="c1")
    moved = _cell("trgo", 1, [1.0], [1.0], machine="B", code="c2", segments=(
        {"from": -1, "to": 40, "code": None, "machine": None},
        {"from": 40, "to": 70, "code": "c1", "machine": "A"},
        {"from": 70, "to": 100, "code": "c2", "machine": "B"}))
    assert provenance.provenance(one, "machine") == ["A"]
    assert provenance.provenance(moved, "machine") == ["A", "B", "not recorded"]
    assert provenance.provenance(moved, "code") == ["c1", "c2", "not recorded"]
    assert provenance.provenance(_cell("trgo", 2, [1.0], [1.0]), "code") == ["not recorded"]
    assert provenance.computed_on([one, moved, one]) == "A (2); A + B + not recorded (1)"


def test_summary_csv_and_report(tmp_path):
    from trgo_jax.study.core.config import validate

    cfg = validate({"name": "t", "targets": ["E1"], "algorithms": ["nsga2"], "seeds": 2, "pop_size": 4,
                    "generations": 6, "benchmark_generation": 2, "source": {"pop_size": 4, "pop_s": 2}},
                   check_modules=False)
    cells = []
    for seed in (0, 1):
        cells.append(_cell("trgo", seed, [10, 8, 6, 5, 4, 4, 4], [2, 1.5, 1.0, 1, 1, 1, 1], evals0=30))
        cells.append(_cell("random", seed, [20, 15, 12, 10, 8, 7, 6], [3, 3, 2, 2, 1.2, 0.9, 0.8]))
    rows = speedup.table3(cells, 2)
    report.write_summary_csv(tmp_path / "summary.csv", cells, rows, penalty=100.0)
    with open(tmp_path / "summary.csv") as f:
        got = list(csv.DictReader(f))
    assert len(got) == 4
    rnd = [g for g in got if g["strategy"] == "random"][0]
    assert float(rnd["evals_to_f1"]) == 40 and float(rnd["gens_to_f1"]) == 6
    assert float(rnd["walking_fraction"]) == pytest.approx(2 / 3)
    assert float(rnd["f1_mean_walking"]) == pytest.approx(2.5)
    plots = report.make_plots(tmp_path, cells, benchmark_generation=2, penalty=100.0)
    from _helpers import plot_pixels, shows_colour
    from trgo_jax.viz.plots import COLORS

    assert sorted(plots) == [("E1", "nsga2", "curves"), ("E1", "nsga2", "fronts")]
    for (_, _, kind), path in plots.items():  # figsize x 110 dpi; each strategy in its colour
        img = plot_pixels(path, size=(440, 1540) if kind == "curves" else (495, 605))
        assert shows_colour(img, COLORS["random"]) and shows_colour(img, COLORS["trgo"]), kind
    assert shows_colour(plot_pixels(plots["E1", "nsga2", "curves"]), "tab:blue")  # Tr-GO's benchmark
    text = report.write_report(tmp_path, cfg, cells, sources=[], rows=rows, plots=plots).read_text()
    assert "Table III analogue" in text and "NSGA-II Tr-GO" in text
    assert "40 [40, 40]" in text  # evaluations to the velocity benchmark, both strategies
    assert "plots/E1__nsga2__curves.png" in text


@pytest.mark.parametrize("walking", [False, True])
def test_report_with_the_paired_analysis(tmp_path, walking):
    """Per terrain: the fixed targets first, Table III both ways in three accountings, hypervolume at
    equal budgets, the final populations, then the per-strategy tables; the source run's cost is
    stated. Cells that predate the walking-only means report without them."""
    from trgo_jax.study.analyse import sections
    from trgo_jax.study.core.config import validate

    cfg = validate({"name": "t", "targets": ["E1"], "algorithms": ["nsga2"], "seeds": 3, "pop_size": 4,
                    "generations": 6, "benchmark_generation": 2, "source": {"pop_size": 4, "pop_s": 2}},
                   check_modules=False)
    cells, sources = [], []
    for seed in (0, 1, 2):
        cells.append(_cell("trgo", seed, [10, 8, 6, 5, 4, 4, 4], [2, 1.5, 1.0, 1, 1, 1, 1], evals0=30))
        cells.append(_cell("random", seed, [20, 15, 12, 10, 8, 7, 6], [3, 3, 2, 2, 1.2, 0.9, 0.8]))
        src = _cell("random", seed, [5] * 9, [1] * 9, terrain="E0")  # 10 + 8 * 5 = 50 evaluations
        sources.append(dataclasses.replace(src, phase="source"))
    if walking:
        for c in cells:
            n = len(c.history["gen"])
            c.history.update(f1_mean_walking=np.full(n, 2.5), f2_mean_walking=np.full(n, 0.6),
                                walking_fraction=np.full(n, 0.8))
    study = sections.build_study(cells, 2, penalty=100.0, sources=sources, source_algorithm=cfg.source_algorithm,
                                 n_boot=100)
    text = report.write_report(tmp_path, cfg, cells, sources=sources, rows=speedup.table3(cells, 2), plots={},
                               study=study).read_text()
    terrain = text.split("## E1")[1]
    heads = [ln.split(":")[0] for ln in terrain.splitlines() if ln.startswith("### ")]
    assert heads == ["### Fixed targets", "### Fixed targets", "### Table III, paired by seed",
                     "### Table III, paired by seed", "### Table III, paired by seed",
                     "### Hypervolume at equal charged evaluations and at the end", "### Anytime curves",
                     "### Final populations", "### Table III analogue", "### Final populations (Tables IV-V analogue)"]
    # the source run (50 evaluations a seed) serves Tr-GO alone here, so Tr-GO is charged all of it
    assert "NSGA-II 50 evaluations a seed (median over 3 source runs), shared by 1 target cells of the seed, 50 each" in text
    assert text.count("Source run's cost") == 3  # the source runs section and under both source-share tables
    share = text.split("### Table III, paired by seed: the same, charged with the source run's share")[1]
    row = next(ln for ln in share.splitlines() if ln.startswith("| NSGA-II | velocity (1/Wv) | Random | Tr-GO's |"))
    # Tr-GO meets its benchmark at generation 2: 30 + 10 charged, + 50 from the source run
    assert row.split(" | ")[7] == "90 [90, 90]"
    assert "| A/A placebo: Tr-GO i vs i+1 |" in text and "A/A placebo: Random" not in text
    if walking:
        assert "6 (walking 2.5, 20% penalised)" in terrain  # Tr-GO's velocity benchmark, generation 2
        assert "| benchmark population, walking-only mean |  | 2.5 [2.5, 2.5] |" in terrain
    else:
        assert "walking" not in terrain.split("### Table III analogue")[0].split("Costs charged")[0]
        assert "| benchmark population, walking-only mean |  | n/a |" in terrain


def test_beside_the_paper_tables():
    """Table III's hours become Tr-GO's speed-up beside ours (E1); Tables IV-V set the paper's
    final means beside ours on the failure terrains, -1 where nobody walks."""

    assert pt.paper_speedup("stability", "nsga2", "random") == "60.41 / 7.04 → 8.6×"
    assert pt.paper_speedup("stability", "nsga2", "platdata") == "∞ / 7.04 → ∞"
    assert pt.family_of("E3_oct11") == "hills, 11 octaves" and pt.family_of("E1") is None
    cells = []
    for seed in (0, 1, 2):
        cells.append(_cell("trgo", seed, [10, 8, 6, 5, 4, 4, 4], [2, 1.5, 1.0, 1, 1, 1, 1], evals0=30))
        cells.append(_cell("random", seed, [20, 15, 12, 10, 8, 7, 6], [3, 3, 2, 2, 1.2, 0.9, 0.8]))
        for s in PAPER_STRATEGIES:
            c = _cell(s, seed, [5] * 4, [1] * 4, terrain="E2_h0.8")
            if s != "random":  # PlatData's and Tr-GO's final populations all fall here
                c = dataclasses.replace(c, pop=dict(c.pop, fell=np.ones(3, bool)))
            cells.append(c)
    rows = speedup.table3(cells, benchmark_generation=2)
    text = "\n".join(pt.beside_the_paper(cells, rows, 100.0))
    assert "### Table III on E1" in text
    # velocity vs Random: 40 / 40 evaluations, 6 / 2 generations (see the test above)
    assert "| NSGA-II velocity, vs Random | 28.42 / 7.68 → 3.7× | 1.00× [1.00×, 1.00×] | 3.00× [3.00×, 3.00×] |" in text
    assert "vs PlatData" not in text  # no PlatData cells on E1
    # the walking individuals of _cell's population: F rows (3, 0.5) and (2, 0.7)
    assert "| rocks, height 0.8 | E2_h0.8 | 43.33 / -1 / -1 | 0.6 / -1 / -1 | 4.45 / -1 / -1 | 2.5 / -1 / -1 |" in text
    assert pt.beside_the_paper([c for c in cells if c.terrain == "E5"], [], 100.0) == []


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 30), st.integers(0, 2**32 - 1))
def test_final_population_json_round_trip_is_exact(n, seed):
    """What a cell's JSON keeps of its final population reads back bit for bit, NaN and inf included."""
    import json

    rng = np.random.default_rng(seed)
    F = (rng.standard_normal((n, 2)) * 10.0 ** rng.integers(-8, 8, (n, 2))).astype(np.float32)
    wv = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    if n:
        F[0, 0], wv[-1] = np.inf, np.nan
    pop = {"fell": rng.random(n) < 0.5, "reversed": rng.random(n) < 0.5, "wv": wv}
    F2, pop2 = cell.final_from_json(json.loads(json.dumps(cell.final_to_json(F, pop))))
    assert F2.dtype == np.float32 and F2.shape == (n, 2) and np.array_equal(F2, F)
    assert pop2["wv"].dtype == np.float64 and np.array_equal(pop2["wv"], wv, equal_nan=True)
    assert all(pop2[k].dtype == bool and np.array_equal(pop2[k], pop[k]) for k in ("fell", "reversed"))


@pytest.mark.parametrize("argv", [["trgo_jax.cli", "report", "RUN"],
                                  ["experiments.sweep", "--out", "RUN", "--report-only"]])
def test_a_report_never_imports_jax(tmp_path, argv):
    """`trgo report RUN` and `python -m experiments.sweep --out RUN --report-only` rebuild a real
    run folder's report (the committed demo study's) and end without JAX in the process."""
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    run = tmp_path / "demo"
    shutil.copytree(repo / "experiments" / "results" / "demo", run)
    (run / "report.md").unlink()
    code = ("import runpy, sys\nsys.argv = sys.argv[1:]\n"
            "try:\n    runpy.run_module(sys.argv[0], run_name='__main__')\nexcept SystemExit as end:\n    rc = end.code\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('jax', 'jaxlib', 'mujoco')))\nsys.exit(rc)")
    env = dict(os.environ, PYTHONPATH=str(repo))
    out = subprocess.run([sys.executable, "-c", code, *[str(run) if a == "RUN" else a for a in argv]], cwd=repo,
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.splitlines()[-1] == "[]", out.stdout  # no module of JAX (or MuJoCo) was imported
    assert f"report: {run / 'report.md'}" in out.stdout
    assert (run / "report.md").read_text().startswith("# Sweep report: demo")


def test_report_only_refuses_the_flags_that_only_change_computing(tmp_path, capsys):
    """--report-only computes nothing: --backend, --rerun and the other computing flags are an
    error naming them, before anything is read or written."""
    from trgo_jax import cli

    argv = ["--out", str(tmp_path / "none"), "--report-only", "--backend", "mjx", "--rerun", "spawn"]
    assert cli.sweep(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --report-only rebuilds the report") and "--backend, --rerun would have no effect" in err
    assert err.count("\n") == 1 and not (tmp_path / "none").exists()
