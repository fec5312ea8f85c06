"""Sweep configs compose: `extends:` lays a file's fields over another config's."""

import pytest

from trgo_jax.study.core import config


def test_warp_configs_are_their_base_plus_the_implementation():
    for base in ("paper", "failure"):
        a, b = config.load(base).to_dict(), config.load(f"{base}_warp").to_dict()
        diff = {k for k in a if a[k] != b[k]}
        assert diff == {"name", "backend", "simulation"}
        assert b["simulation"] == {**a["simulation"], "impl": "warp"} and b["backend"] == "mjx"


def test_extends_merges_mappings_and_replaces_the_rest(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text("extends: demo\nname: mine\ntargets: [E2]\nsimulation: {episode_s: 1.0}\n"
                 "source: {generations: 3}\n")
    c, demo = config.load(p), config.load("demo")
    assert (c.name, c.targets, c.simulation["episode_s"]) == ("mine", ("E2",), 1.0)
    assert c.source.generations == 3 and c.source.pop_size == demo.source.pop_size  # merged
    assert c.transfer == demo.transfer and c.robot == "hexapod"
    q = tmp_path / "child.yaml"
    q.write_text("extends: mine.yaml\nseeds: [0, 1]\n")  # a path relative to the file
    assert config.load(q).seeds == (0, 1) and config.load(q).targets == ("E2",)


def test_extends_errors_name_the_problem(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("extends: b.yaml\n")
    b.write_text("extends: a.yaml\n")
    with pytest.raises(config.ConfigError, match="loops back"):
        config.load(a)
    (tmp_path / "c.yaml").write_text("extends: nonesuch\n")
    with pytest.raises(config.ConfigError, match="not found; built-in configs: .*demo"):
        config.load(tmp_path / "c.yaml")
    (tmp_path / "d.yaml").write_text("extends: [demo]\n")
    with pytest.raises(config.ConfigError, match="'extends' must be a config name or path"):
        config.load(tmp_path / "d.yaml")


def test_robot_field_is_checked():
    raw = config.resolve(config._find("demo"))
    with pytest.raises(config.ConfigError, match="robot.*hexapod, quadruped"):
        config.validate({**raw, "robot": "octopod"})
    with pytest.raises(config.ConfigError, match="sampling.*trot"):
        config.validate({**raw, "robot": "quadruped", "sampling": "tripod"})
    assert config.validate({**raw, "robot": "quadruped", "sampling": "trot"}).robot == "quadruped"


def test_physics_options_are_checked_by_name():
    raw = config.resolve(config._find("demo"))
    sim = lambda physics: {**raw, "simulation": {**raw.get("simulation", {}), "physics": physics}}
    with pytest.raises(config.ConfigError, match=r"simulation\.physics\.collider.*auto, exact, proxies"):
        config.validate(sim({"collider": "spheres"}))
    with pytest.raises(config.ConfigError, match=r"simulation\.physics\.contact.*body, feet"):
        config.validate(sim({"contact": "torso"}))
    with pytest.raises(config.ConfigError, match=r"simulation\.physics\.contacts.*collider"):
        config.validate(sim({"contacts": 12}))
    assert config.validate(sim({"collider": "proxies"})).simulation["physics"] == {"collider": "proxies"}


def test_the_ablation_config_runs_every_strategy_of_the_registry():
    from trgo_jax import transfer

    cfg = config.load("ablation")
    assert cfg.strategies == transfer.STRATEGIES and cfg.seeds == tuple(range(15))
    assert (cfg.targets, cfg.algorithms, cfg.pop_size, cfg.generations) == (("E1",), ("nsga2",), 200, 100)
    budgets = {s: sum(transfer.simulation_budget(s, cfg.pop_size, cfg.source.pop_s, **cfg.transfer).values())
               for s in cfg.strategies}
    assert budgets["best_of_k"] == budgets["trgo"] == 8100 and budgets["trgo_lean"] == 1000
