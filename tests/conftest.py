"""Test ordering for two workers (pytest-xdist, one file per worker at a time): the files that
compile the most XLA programs go first, so that the short ones fill in around them rather than
one long file finishing alone at the end. And one persistent XLA compilation cache for every
process the tests start (sweeps, reports, benchmarks): each would otherwise compile the same
programs again."""

import os

import pytest

# the slowest files first, longest first (seconds on 2 cores, `--durations=0` summed by file:
# pool 160, sim 118, sharding 116, contact 110, sweep_resume 109, faults 89, moea_algorithms 71,
# transfer_strategies 34, viz_rerun 31, minimize 27, moea_operators 26): the longest-first order
# keeps the two workers' loads within a short file of each other
FIRST = ("test_pool.py", "test_sim.py", "test_sharding.py", "test_contact.py", "test_sweep_resume.py",
         "test_faults.py", "test_moea_algorithms.py", "test_transfer_strategies.py", "test_viz_rerun.py",
         "test_minimize.py", "test_moea_operators.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))  # stable: file order kept otherwise


@pytest.fixture(scope="session", autouse=True)
def _shared_xla_cache(tmp_path_factory):
    """Set in the environment every process a test starts inherits (the test processes' own JAX
    has read its configuration by then and keeps its in-memory cache): a folder all workers of
    this run share."""
    os.environ["JAX_COMPILATION_CACHE_DIR"] = str(tmp_path_factory.getbasetemp().parent / "xla-cache")
    os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
