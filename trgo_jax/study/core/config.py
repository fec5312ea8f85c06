"""Sweep configuration files: lookup by name, ``extends:`` composition, loading and validation.

A config is a YAML mapping of the fields in trgo_jax.study.core.schema. A bare name (``demo``,
``paper``) is one of the built-in configs, shipped with the package as ``trgo_jax.config_data``
(the repository's ``experiments/configs/``; setup.py), so ``trgo sweep --config paper`` works
from any directory.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import yaml

from trgo_jax.study.core.schema import ConfigError, SourceConfig, SweepConfig, terrain_name
from trgo_jax.study.core.validate import validate

__all__ = ["CONFIG_DIR", "ConfigError", "SourceConfig", "SweepConfig", "available", "load", "merge",
           "resolve", "terrain_name", "validate"]


def _config_dir() -> Path:
    """The built-in configs' folder: the package ``trgo_jax.config_data`` (in an editable install,
    the checkout's ``experiments/configs/`` itself), or that folder of a checkout on ``PYTHONPATH``
    that was not installed."""
    from importlib.resources import files

    try:
        return Path(str(files("trgo_jax.config_data")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "experiments" / "configs"


CONFIG_DIR = _config_dir()


def available() -> list[str]:
    """Names of the built-in configs."""
    return sorted(q.stem for q in CONFIG_DIR.glob("*.yaml"))


def _find(path) -> Path:
    """A config file: a path, or a bare name looked up in the built-in configs (NAME.yaml)."""
    p = Path(path)
    if not p.exists() and p.suffix == "" and (CONFIG_DIR / f"{p.name}.yaml").exists():
        p = CONFIG_DIR / f"{p.name}.yaml"
    if not p.exists():
        names = ", ".join(available())
        raise ConfigError(f"config file {str(path)!r} not found; built-in configs: {names}")
    return p


def _read(p: Path) -> dict:
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"config file {str(p)!r} is not valid YAML: {' '.join(str(err).split())}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"config file {str(p)!r} cannot be read ({type(err).__name__}: {err})") from None
    if raw is not None and not isinstance(raw, dict):
        raise ConfigError(f"config file {str(p)!r} must be a mapping of fields, got {type(raw).__name__}")
    return raw or {}


def merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``: mappings merge key by key, anything else replaces."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def resolve(p: Path, _seen: tuple = ()) -> dict:
    """The mapping of config file ``p`` with its ``extends:`` chain applied: ``extends: NAME``
    (a built-in name or a path relative to the file) loads that config first and lays this
    file's fields over it (mappings merge, lists and values replace)."""
    raw = _read(p)
    parent = raw.pop("extends", None)
    if parent is None:
        return raw
    if not isinstance(parent, str):
        raise ConfigError(f"config file {str(p)!r}: 'extends' must be a config name or path, got {parent!r}")
    q = Path(parent)
    q = _find(p.parent / q if not q.is_absolute() and (p.parent / q).exists() else parent)
    if q.resolve() in _seen + (p.resolve(),):
        raise ConfigError(f"config file {str(p)!r}: 'extends' loops back to {str(q)!r}")
    return merge(resolve(q, _seen + (p.resolve(),)), raw)


def read(path: str | os.PathLike) -> dict:
    """A config's fields (a built-in name or a file) with its ``extends:`` chain applied, not yet
    validated."""
    return resolve(_find(path))


def load(path: str | os.PathLike | None, *, check_modules: bool = True) -> SweepConfig:
    """Load and validate a YAML config; None loads the built-in demo (configs/demo.yaml).

    A bare name (no suffix, not a file) is looked up in the built-in configs (NAME.yaml); a config
    may build on another with ``extends:`` (:func:`resolve`).
    """
    p = _find(CONFIG_DIR / "demo.yaml" if path is None else path)
    return validate(resolve(p), check_modules=check_modules)
