"""Test ordering for two workers (pytest-xdist, one file per worker at a time): the files that
compile the most XLA programs go first, so that the short ones fill in around them rather than
one long file finishing alone at the end."""

# the slowest files first (each about a minute or more on 2 cores)
FIRST = ("test_sim.py", "test_pool.py", "test_sharding.py", "test_sweep_resume.py", "test_contact.py",
         "test_faults.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))  # stable: file order kept otherwise
