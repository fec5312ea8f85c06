"""benchmarks._out: default output folder, rows saved as they finish, a missing extra named."""

import json
import sys

import pytest

from benchmarks import _out


def test_results_are_saved_row_by_row_outside_the_committed_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = _out.Results(_out.out_path(None, "b"), {"device": "d", "rows": []},
                       lambda r: f"{len(r['rows'])} rows\n")
    res.add("rows", {"n": 1})
    path = tmp_path / "runs" / "benchmarks" / "b"
    assert json.loads(path.with_suffix(".json").read_text())["rows"] == [{"n": 1}]  # saved at once
    res.add("rows", {"n": 2})
    assert path.with_suffix(".md").read_text() == "2 rows\n"
    assert _out.out_path("benchmarks/results/x", "b").as_posix() == "benchmarks/results/x"  # only when asked


def test_a_missing_extra_is_named_in_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymoo", None)  # as if the bench extra were not installed
    with pytest.raises(SystemExit) as exc:
        _out.require("pymoo", instead="--no-pymoo")
    assert exc.value.code == ('error: pymoo is not installed; it comes with the bench extra: pip install -e ".[bench]", '
                              'or pass --no-pymoo to run without it')
    from benchmarks import moea, quality

    for main in (moea.main, quality.main):
        with pytest.raises(SystemExit, match=r'pip install -e "\.\[bench\]"'):
            main(["--out", "never-written"])


def test_throughput_rows_give_the_cpu_cost_beside_the_wall_clock_rate():
    """A real native row gives steps per CPU-second of the process beside the wall-clock rate,
    and the table prints both."""
    import jax

    from benchmarks import throughput
    from trgo_jax import terrains

    row = throughput.time_backend("native", terrains.load("E0"), 4, 0.2, (100, 50), 1, jax.random.PRNGKey(0))
    assert row["steps_per_cpu_s"] > 0 and row["steps_per_s"] > 0
    text = throughput.markdown({"device": "d", "command": "c", "date": "t", "cores": 2, "reference": {},
                                "rows": [row]})
    assert "steps per CPU-s" in text and f"{row['steps_per_cpu_s']:,.0f} |" in text


def test_process_rates_say_when_a_worker_dies_and_run_short_episodes():
    """benchmarks.rates: an episode shorter than the workers' warm-up still runs (it used to
    leave the caller waiting on a dead worker), and a worker that dies is an error at once."""
    import numpy as np

    from benchmarks import rates
    from trgo_jax.robots import hexapod

    X = np.stack([hexapod.tripod()] * 2)
    assert rates.rollout_processes_rate("E0", X, 0.1, 2) > 0  # 20 steps, below the 50-step warm-up
    with pytest.raises(RuntimeError, match="exited with status"):
        rates.rollout_processes_rate("no_such_terrain", X, 0.1, 2)


def test_sweep_rate_names_the_allowed_targets():
    from benchmarks import sweep_rate

    with pytest.raises(SystemExit, match=r"--targets E9: not targets of paper_cpu \(allowed: E1, E2, E3\)"):
        sweep_rate.main(["--targets", "E9", "--out", "never-written"])


def test_sweep_rate_splits_the_wall_time_into_physics_and_the_rest():
    from benchmarks import sweep_rate

    sat = {"steps_per_s": 31_000.0, "median_steps_per_s": 30_000.0, "steps_per_cpu_s": 15_000.0}
    sweep = {"units": 12, "gaits": 17_025, "steps": 6_810_000, "wall_s": 250.0, "steps_per_s": 27_240.0,
             "sim_s": 225.0,
             "sim_steps_per_s": 6_810_000 / 225.0, "process_cpu_s": 490.0, "steps_per_cpu_s": 13_898.0,
             "share": 0.908, "share_cpu": 0.93, "share_evolved": 0.8}
    r = {"device": "cpu", "command": "python -m benchmarks.sweep_rate", "code": "abc", "date": "d", "cores": 2,
         "load_before": 0.1, "load_after": 0.2, "config": "paper_cpu", "targets": ["E1"], "seeds": "0",
         "batch": 256, "repeat": 3, "saturated_before": sat, "saturated_between": sat, "sweep_cold": sweep}
    md = sweep_rate.markdown(r)
    assert "| native saturated, random gaits, between the sweeps | 30,000; 31,000 | 15,000 | | |" in md
    assert ("| sweep sustained, cold XLA cache (250 s, 490 CPU-s) | 27,240 | 13,898 | **0.91** (0.93 per CPU-s) "
            "| 0.80 |") in md
    assert "The cold-cache sweep simulated for 225 s of its 250 s (90%), at 30,267 steps/s inside its rollouts" in md


def test_sweep_rate_compares_a_run_with_the_published_cells_value_for_value(tmp_path):
    """--compare: the published demo's cells, written out as a run folder's, are the same; one
    number changed in a history column, or in the final population, is a difference; a newer
    column and the wall time are not compared."""
    import gzip
    import json
    from pathlib import Path

    from benchmarks import sweep_rate

    published = Path(__file__).resolve().parents[1] / "experiments" / "results" / "demo"
    cells = {p.name[:-len(".json.gz")]: json.loads(gzip.decompress(p.read_bytes()))
             for p in sorted((published / "cells").glob("*.json.gz"))}
    assert len(cells) == 3
    run = tmp_path / "run"
    (run / "cells").mkdir(parents=True)
    for name, cell in cells.items():
        cell["history"]["wall_s"] = [w + 1.0 for w in cell["history"]["wall_s"]]
        cell["history"]["a_newer_column"] = [0.0]
        (run / "cells" / f"{name}.json").write_text(json.dumps(cell))
    assert sweep_rate.compare_cells(run, published) == {
        "published": str(published), "identical": 3, "differing": [], "not_published": [],
        "published_code": sorted({c["code"] for c in cells.values()})}
    first, second = sorted(cells)[:2]
    changed = dict(cells[first], history=dict(cells[first]["history"]))
    changed["history"]["hv"] = changed["history"]["hv"][:-1] + [changed["history"]["hv"][-1] + 1e-9]
    (run / "cells" / f"{first}.json").write_text(json.dumps(changed))
    final = dict(cells[second]["final"], F=[[-f for f in row] for row in cells[second]["final"]["F"]])
    (run / "cells" / f"{second}.json").write_text(json.dumps(dict(cells[second], final=final)))
    (run / "cells" / "E9__nsga2__random__s0.json").write_text(json.dumps(cells[first]))
    r = sweep_rate.compare_cells(run, published)
    assert (r["identical"], r["differing"], r["not_published"]) == (1, [first, second], ["E9__nsga2__random__s0"])
    assert "1 of 3 target cells of the empty-cache sweep" in sweep_rate.markdown(
        {"device": "cpu", "command": "c", "code": "abc", "date": "d", "cores": 2, "load_before": 0.1,
         "config": "demo", "targets": ["E1"], "seeds": "0", "batch": 256, "repeat": 3, "compared": r})


def test_sweep_rate_refuses_a_compare_folder_without_cells(tmp_path):
    from benchmarks import sweep_rate

    with pytest.raises(SystemExit, match="--compare .*: not a published folder"):
        sweep_rate.main(["--compare", str(tmp_path), "--out", "never-written"])
