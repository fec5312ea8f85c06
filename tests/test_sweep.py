"""The study engine (trgo_jax.study: grid, config, sweep): validation before compute, grid expansion, sharding, keys."""

import os
from pathlib import Path

import jax
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from trgo_jax.study.core import config, grid, runfolder, schema
from trgo_jax import cli
from trgo_jax.study.run import records

REPO = Path(__file__).resolve().parents[1]

BASE = {
    "name": "bad", "seeds": [0], "simulation": {"episode_s": 0.5},
    "source": {"pop_size": 8, "generations": 1, "pop_s": 4},
    "targets": ["E1"], "algorithms": ["nsga2"], "strategies": ["random", "platdata", "trgo"],
    "pop_size": 8, "generations": 1, "benchmark_generation": 1, "transfer": {"dim": 2},
}


def _with(**changes):
    raw = yaml.safe_load(yaml.safe_dump(BASE))
    for k, v in changes.items():
        if "." in k:
            a, b = k.split(".")
            raw[a][b] = v
        else:
            raw[k] = v
    return raw


@pytest.mark.parametrize("changes, needle", [
    ({"algorithms": ["nsga3"]}, "'algorithms': got 'nsga3'; allowed: nsga2, rmmeda, mopso"),
    ({"strategies": ["random", "transfer"]}, "'strategies': got 'transfer'; allowed: random, platdata, trgo"),
    ({"targets": ["E9"]}, "'targets': terrain 'E9' cannot be loaded"),
    ({"source.terrain": "nowhere.yaml"}, "'source.terrain': terrain 'nowhere.yaml' cannot be loaded"),
    ({"pop_size": -5}, "'pop_size': got -5; allowed: an integer >= 2"),
    ({"generations": 0}, "'generations': got 0; allowed: an integer >= 1"),
    ({"source.pop_size": -1}, "'source.pop_size': got -1"),
    ({"source.pop_s": 12}, "'source.pop_s': got 12; allowed: an integer <= source.pop_size (8)"),
    ({"pop_size": 3}, "'pop_size': got 3; allowed: an integer >= source.pop_s (4)"),
    ({"seeds": -2}, "'seeds': got -2"),
    ({"backend": "cuda"}, "'backend': got 'cuda'; allowed: auto, mjx, native"),
    ({"generatoins": 3}, "'generatoins'"),
    ({"simulation": {"episod_s": 1.0}}, "'simulation.episod_s'"),
    ({"simulation": {"episode_s": -1.0}}, "'simulation.episode_s': got -1.0"),
    ({"benchmark_generation": 5}, "'benchmark_generation': got 5; allowed: an integer in [0, generations=1]"),
    ({"transfer": {"solver": "newton"}}, "'transfer.solver': got 'newton'; allowed: es, surrogate, nearest"),
    ({"transfer": {"dim": 5}}, "'transfer.dim': got 5; allowed: an integer in [1, source.pop_s = 4]"),
    ({"transfer": {"dim": 2, "X_source": 1}}, "'transfer.X_source'"),
    ({"hv_ref": {"E1": [25.0]}}, "'hv_ref.E1'"),
    ({"algorithm_params": {"nsga2": {"eta_c": -1}}}, "'algorithm_params.nsga2': nsga2: eta_c must be >= 0"),
])
def test_bad_config_fails_before_compute(tmp_path, capsys, changes, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_with(**changes)))
    out = tmp_path / "run"
    rc = cli.sweep(["--config", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err, err
    assert not out.exists()  # refused before the run folder, so before any simulation


def test_an_algorithm_registered_by_the_user_runs_in_a_sweep_by_name(tmp_path, capsys):
    from trgo_jax import moea

    moea.register("test-nsga2-copy", lambda **cfg: moea.nsga2(**cfg), override=True)
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(_with(algorithms=["test-nsga2-copy"], strategies=["random"],
                                         algorithm_params={"test-nsga2-copy": {"eta_c": 15.0}})))
    out = tmp_path / "run"
    rc = cli.sweep(["--config", str(path), "--out", str(out), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    assert (out / "cells" / "E1__test-nsga2-copy__random__s0.npz").is_file()
    assert "test-nsga2-copy" in (out / "report.md").read_text()


def test_unwritable_output_and_bad_cli(tmp_path, capsys):
    path = tmp_path / "ok.yaml"
    path.write_text(yaml.safe_dump(BASE))
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    rc = cli.sweep(["--config", str(path), "--out", str(blocker / "run"), "--no-progress"])
    assert rc == 2 and "is not writable" in capsys.readouterr().err
    rc = cli.sweep(["--config", str(path), "--out", str(tmp_path / "r"), "--shard", "2/2"])
    assert rc == 2 and "--shard: got '2/2'" in capsys.readouterr().err
    rc = cli.sweep(["--config", str(path), "--out", str(tmp_path / "r"), "--rerun", "save:"])
    assert rc == 2 and "--rerun" in capsys.readouterr().err
    rc = cli.sweep(["--config", str(path), "--out", str(tmp_path / "r"), "--fresh", "--shard", "0/2"])
    assert rc == 2 and "would delete the other shards" in capsys.readouterr().err
    rc = cli.sweep(["--config", str(tmp_path / "missing.yaml")])
    assert rc == 2 and "built-in configs: " in capsys.readouterr().err


def test_builtin_configs_are_valid():
    for name in ("demo", "quick", "paper", "failure"):
        cfg = config.load(name)
        assert cfg.name == name
    paper = config.load("paper")
    assert (paper.source.pop_size, paper.source.generations, paper.source.pop_s) == (200, 100, 100)
    assert (paper.pop_size, paper.generations, paper.benchmark_generation) == (200, 100, 10)
    assert paper.targets == ("E1", "E2", "E3") and len(paper.seeds) == 10
    assert set(paper.algorithms) == set(schema.ALGORITHMS) and set(paper.strategies) == set(schema.PAPER_STRATEGIES)
    assert config.load(None).name == "demo"
    # the Warp failure study is failure.yaml's protocol on MuJoCo Warp,
    # and paper_warp is paper.yaml's
    for warp_name, name in (("failure_warp", "failure"), ("paper_warp", "paper")):
        fw, f = config.load(warp_name).to_dict(), config.load(name).to_dict()
        assert (fw.pop("backend"), fw["simulation"].pop("impl"), f.pop("backend")) == ("mjx", "warp", "auto")
        for c in (fw, f):
            c.pop("name"), c.pop("description")
        assert fw == f


def test_changed_config_is_refused_in_the_same_folder(tmp_path):
    cfg = config.validate(BASE, check_modules=False)
    run = runfolder.RunFolder(tmp_path / "r")
    runfolder.prepare_run_folder(run, cfg, fresh=False)
    runfolder.prepare_run_folder(run, cfg, fresh=False)  # same config: fine
    other = config.validate(dict(BASE, generations=2, benchmark_generation=1), check_modules=False)
    with pytest.raises(config.ConfigError, match="fields differ: generations"):
        runfolder.prepare_run_folder(run, other, fresh=False)
    grown = config.validate(dict(BASE, targets=["E1", "E2"], seeds=[0, 1]), check_modules=False)
    runfolder.prepare_run_folder(run, grown, fresh=False)  # a larger grid may reuse the folder...
    assert yaml.safe_load((run.root / "config.yaml").read_text())["targets"] == ["E1", "E2"]
    with pytest.raises(config.ConfigError, match="fields differ: seeds, targets"):
        runfolder.prepare_run_folder(run, cfg, fresh=False)  # ...a smaller one may not
    (run.cells / "x.npz").write_text("stale")
    runfolder.prepare_run_folder(run, other, fresh=True)
    assert not (run.cells / "x.npz").exists()


@settings(max_examples=40, deadline=None)
@given(n_t=st.integers(1, 3), n_a=st.integers(1, 3), n_s=st.integers(1, 3), n_seeds=st.integers(1, 4),
       n_shards=st.integers(1, 7), batch=st.booleans(), same=st.booleans())
def test_shards_partition_the_grid(n_t, n_a, n_s, n_seeds, n_shards, batch, same):
    raw = dict(BASE, targets=["E1", "E2", "E3"][:n_t], algorithms=list(schema.ALGORITHMS[:n_a]),
               strategies=list(schema.PAPER_STRATEGIES[:n_s]), seeds=n_seeds,
               source=dict(BASE["source"], algorithm="same" if same else "nsga2"))
    cfg = config.validate(raw, check_modules=False)
    sources, targets = grid.expand(cfg, batch_seeds=batch)
    assert len({u.uid for u in targets}) == len(targets)
    cells = [c for u in targets for c in u.cell_ids()]
    assert len(cells) == len(set(cells)) == n_t * n_a * n_s * n_seeds
    parts = [grid.shard(targets, k, n_shards) for k in range(n_shards)]
    assert [u for p in parts for u in p] == targets  # disjoint, complete, in order
    assert max(map(len, parts)) - min(map(len, parts)) <= 1
    assert grid.shard(targets, 0, n_shards) == grid.expand(cfg, batch)[1][:len(parts[0])]
    # every target unit has exactly one source unit with its algorithm's source and its seeds
    for u in targets:
        assert sum(s.algorithm == cfg.source_algorithm(u.algorithm) and s.seeds == u.seeds for s in sources) == 1


def test_keys_depend_on_cell_identity_only():
    key = lambda seed, *identity: grid.cell_key(grid.Unit(*identity, (seed,)), seed)  # noqa: E731
    k = key(3, "target", "E1", "nsga2", "trgo")
    assert np.array_equal(k, key(3, "target", "terrains/E1.yaml", "nsga2", "trgo"))
    assert np.array_equal(k, grid.cell_key(grid.Unit("target", "E1", "nsga2", "trgo", (1, 3)), 3))  # seeds batched
    others = [key(4, "target", "E1", "nsga2", "trgo"), key(3, "target", "E2", "nsga2", "trgo"),
              key(3, "target", "E1", "mopso", "trgo"), key(3, "target", "E1", "nsga2", "random"),
              key(3, "source", "E1", "nsga2", "trgo")]
    assert all(not np.array_equal(k, o) for o in others)
    assert grid.stable_hash("target", "E1") == 0x7FFFFFFF & __import__("zlib").crc32(b"target|E1")
    assert np.array_equal(jax.random.key_data(jax.random.wrap_key_data(k)), k)


def test_lookup_rows_tracks_metrics_through_selection():
    rng = np.random.default_rng(0)
    pool = rng.random((10, 54)).astype(np.float32)
    m = {"success": np.arange(10) % 3 == 0, "wv": np.arange(10, dtype=float)}
    pick = np.array([7, 0, 3, 3, 9])
    got = records.lookup_rows(pool[pick], pool, m)
    assert np.array_equal(got["wv"], pick.astype(float)) and np.array_equal(got["success"], m["success"][pick])
    stranger = records.lookup_rows(rng.random((1, 54)).astype(np.float32), pool, m)
    assert np.isnan(stranger["wv"][0]) and not stranger["success"][0]


def test_the_sweep_sets_xlas_cpu_flag_before_jax_starts():
    """The XLA-CPU scheduler flag (docs/parallel.md: a vmapped mjx.step can hang) only counts if it is
    in XLA_FLAGS when JAX starts its backend, which the sweep's engine does before it imports
    trgo_jax: importing the sweep module must set it."""
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    code = "import os, experiments.sweep; print(os.environ.get('XLA_FLAGS', ''))"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "--xla_cpu_enable_concurrency_optimized_scheduler=false" in out.stdout


def test_sweeps_keep_a_persistent_xla_cache_but_not_for_warp(tmp_path, monkeypatch):
    """trgo_jax.study.run.xla_cache: the user's JAX_COMPILATION_CACHE_DIR wins (empty: none);
    else a folder under XDG_CACHE_HOME, set in JAX's config; none for MuJoCo Warp."""
    from trgo_jax.study.run import xla_cache

    before = jax.config.jax_compilation_cache_dir
    min_time = jax.config.jax_persistent_cache_min_compile_time_secs
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", "")
    assert xla_cache.enable("native", "jax") is None
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(tmp_path / "mine"))
    assert xla_cache.enable("native", "jax") == str(tmp_path / "mine")
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    try:
        assert xla_cache.enable("mjx", "warp") is None and jax.config.jax_compilation_cache_dir == before
        folder = tmp_path / "xdg" / "trgo_jax" / "xla"
        assert xla_cache.enable("mjx", "jax") == str(folder) and folder.is_dir()
        assert jax.config.jax_compilation_cache_dir == str(folder)
    finally:  # this process's JAX as it was
        jax.config.update("jax_compilation_cache_dir", before)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", min_time)
