"""Which files a wheel installs; everything else is in pyproject.toml.

Only the ``trgo_jax`` package goes into site-packages (``experiments/``, ``benchmarks/``,
``tools/`` and ``tests/`` run from a checkout). The terrain definitions stay at the top level
of the repository, in ``terrains/``, and are installed as the package ``trgo_jax.terrain_data``
(mapped with ``package_dir``, in editable installs too), so that
``importlib.resources.files("trgo_jax.terrain_data")`` finds them in every kind of install.
pyproject.toml cannot add a mapped package beside ``packages.find``, hence this file.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["trgo_jax", "trgo_jax.*"]) + ["trgo_jax.terrain_data"],
    package_dir={"trgo_jax.terrain_data": "terrains"},
    package_data={"trgo_jax.terrain_data": ["*.yaml"]},
)
