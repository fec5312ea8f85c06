"""Which files a wheel installs; everything else is in pyproject.toml.

Only the ``trgo_jax`` package goes into site-packages (``experiments/``, ``benchmarks/``,
``tools/`` and ``tests/`` run from a checkout). The terrain definitions stay at the top level
of the repository, in ``terrains/``, and the built-in study configs in ``experiments/configs/``;
they are installed as the packages ``trgo_jax.terrain_data`` and ``trgo_jax.config_data``
(mapped with ``package_dir``, in editable installs too), so that ``importlib.resources`` finds
them in every kind of install and ``trgo sweep --config paper`` works from any directory.
pyproject.toml cannot add a mapped package beside ``packages.find``, hence this file.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["trgo_jax", "trgo_jax.*"]) + ["trgo_jax.terrain_data", "trgo_jax.config_data"],
    package_dir={"trgo_jax.terrain_data": "terrains", "trgo_jax.config_data": "experiments/configs"},
    package_data={"trgo_jax.terrain_data": ["*.yaml"], "trgo_jax.config_data": ["*.yaml"]},
)
