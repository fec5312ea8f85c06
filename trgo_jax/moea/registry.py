"""Algorithms by name: a registry of factories, in the manner of MuJoCo Playground's environments.

    moea.names()                        # ('mopso', 'nsga2', 'rmmeda')
    algo = moea.get("nsga2", eta_c=15)  # the factory called with its config fields
    moea.register("my_es", MyES)        # any factory whose product has init/ask/tell/population

A factory is a callable taking keyword configuration and returning an algorithm (see
`base.check_algorithm`); an algorithm object itself can be registered too, and then `get`
returns it as it is. Names are unique: registering a taken name raises unless `override=True`.
"""

from __future__ import annotations

from collections.abc import Callable
from types import MappingProxyType
from typing import Any

from trgo_jax.moea.base import PROTOCOL, check_algorithm
from trgo_jax.moea.mopso import mopso
from trgo_jax.moea.nsga2 import nsga2
from trgo_jax.moea.rmmeda import rmmeda

__all__ = ["register", "get", "names", "FACTORIES"]

_FACTORIES: dict[str, Callable[..., Any]] = {}
FACTORIES = MappingProxyType(_FACTORIES)  # name -> factory, read-only and always current


def register(name: str, factory, *, override: bool = False) -> None:
    """Make `factory` available as `get(name, **config)`.

    factory: a callable `(**config) -> algorithm` (a class is one), or an algorithm object
    (anything with init/ask/tell/population), which `get` then returns unchanged and without
    configuration.
    A name already taken raises ValueError unless override is True.
    """
    if not isinstance(name, str) or not name.strip() or name != name.strip():
        raise ValueError(f"register: name must be a non-empty string without surrounding spaces, got {name!r}")
    if not isinstance(factory, type) and all(callable(getattr(factory, m, None)) for m in PROTOCOL):
        factory = _Fixed(factory)
    elif not callable(factory):
        raise TypeError(f"register: factory for {name!r} must be a callable returning an algorithm "
                        f"or an algorithm with {', '.join(PROTOCOL)}; got {factory!r}")
    if name in _FACTORIES and not override:
        raise ValueError(f"register: an algorithm named {name!r} is already registered; "
                         "pass override=True to replace it")
    _FACTORIES[name] = factory


def get(name: str, **config):
    """The algorithm registered as `name`, built with the given config fields."""
    try:
        factory = _FACTORIES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown algorithm {name!r}; registered: {', '.join(names())}") from None
    return check_algorithm(factory(**config), f"the factory registered as {name!r} returned")



def names() -> tuple[str, ...]:
    """The registered names, sorted."""
    return tuple(sorted(_FACTORIES))


class _Fixed:
    """A registered algorithm object: `get` returns it and accepts no configuration."""

    def __init__(self, algo):
        self.algo = algo

    def __call__(self, **config):
        if config:
            raise TypeError(f"this registered algorithm takes no configuration, got {sorted(config)}")
        return self.algo


for _name, _factory in (("nsga2", nsga2), ("rmmeda", rmmeda), ("mopso", mopso)):
    register(_name, _factory)
