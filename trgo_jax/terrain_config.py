"""A terrain YAML's fields, their defaults and limits, checked with errors that name the field
(``docs/terrains.md`` lists the fields): :func:`validate` resolves the mapping a terrain YAML holds
into the config ``trgo_jax.terrains.generate`` bakes, and :func:`check_range` refuses relief the
model's heightfield cannot hold.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

HALF_SIZE = 3.0
"""Default half-size of the field, metres (the field spans [-3, 3]^2; cell 6/127 = 4.7 cm)."""
ROCK_HEIGHT_SCALE = 0.25
"""Metres per paper rock-height unit: 0.5 -> rocks up to 0.125 m (about the torso's 0.12 m
ground clearance, within the legs' ~0.2 m reach below the hips: hard but passable); 1.0 -> up
to 0.25 m, beyond the reach. A starting value, to be tuned against the robot."""
MAX_HEIGHT = 1.0
"""The most relief (m above the terrain's lowest point) a terrain may have: the elevation range
above z = 0 of the model's fixed heightfield (``trgo_jax.robots.arena.HFIELD_Z - HFIELD_OFFSET``)."""
_ROCK_DEFAULTS = {"count": 400, "radius": [0.05, 0.15], "clear_radius": 0.4}


class TerrainConfigError(ValueError):
    """A terrain name, YAML file or field is invalid; the message names the field."""


def validate(raw: Any, src: str) -> dict:
    """The resolved config of a terrain YAML's mapping ``raw``, defaults filled in; a bad field
    raises :class:`TerrainConfigError` naming ``src`` and the field."""
    if not isinstance(raw, dict):
        raise TerrainConfigError(f"{src}: a terrain YAML must be a mapping, got {type(raw).__name__}")
    _no_unknown(raw, {"description", "seed", "half_size", "hills", "rocks"}, "", src)
    cfg: dict = {
        "description": str(raw.get("description", "")),
        "seed": _int(raw, "seed", 0, 2**31 - 1, src, default=0),
        "half_size": _float(raw, "half_size", 0.5, 20.0, src, default=HALF_SIZE),
    }
    if raw.get("hills") is not None:
        hills = _section(raw, "hills", src)
        if "height" in hills:
            raise TerrainConfigError(
                f"{src}: field 'hills.height' is now 'hills.amplitude': metres multiplying the "
                "fractal sum (Webots' scaling, no re-normalisation to a peak-to-peak height)")
        _no_unknown(hills, {"octaves", "amplitude"}, "hills.", src)
        cfg["hills"] = {
            "octaves": _int(hills, "octaves", 1, 12, src, prefix="hills."),
            "amplitude": _float(hills, "amplitude", 0.0, MAX_HEIGHT, src, prefix="hills.", open_low=True),
        }
    if raw.get("rocks") is not None:
        rocks = _section(raw, "rocks", src)
        _no_unknown(rocks, {"height", "height_scale", "count", "radius", "clear_radius"},
                    "rocks.", src)
        p = "rocks."
        cfg["rocks"] = {
            "height": _float(rocks, "height", 0.0, 10.0, src, prefix=p),
            "height_scale": _float(rocks, "height_scale", 0.0, 2.0, src, prefix=p,
                                   default=ROCK_HEIGHT_SCALE, open_low=True),
            "count": _int(rocks, "count", 0, 20000, src, prefix=p,
                          default=_ROCK_DEFAULTS["count"]),
            "radius": _radius(rocks, src),
            "clear_radius": _float(rocks, "clear_radius", 0.0, cfg["half_size"], src, prefix=p,
                                   default=_ROCK_DEFAULTS["clear_radius"]),
        }
    return cfg


def check_range(heights: np.ndarray, cfg: dict, src: str) -> None:
    """The generated relief must fit the model's heightfield (``MAX_HEIGHT`` above its lowest
    point); the error names the fields that set it."""
    top = float(heights.max())
    if top > MAX_HEIGHT:
        fields = [f for f, k in (("hills.amplitude", "hills"), ("rocks.height x rocks.height_scale", "rocks"))
                  if k in cfg]
        raise TerrainConfigError(
            f"{src}: the terrain rises {top:.3f} m above its lowest point, more than the "
            f"{MAX_HEIGHT} m the model's heightfield holds; lower {' or '.join(fields)}")


def _no_unknown(d: dict, allowed: set, prefix: str, src: str) -> None:
    extra = sorted(str(k) for k in d if k not in allowed)
    if extra:
        raise TerrainConfigError(
            f"{src}: unknown field(s) {', '.join(prefix + k for k in extra)}; "
            f"allowed: {', '.join(prefix + k for k in sorted(allowed))}")


def _section(raw: dict, key: str, src: str) -> dict:
    v = raw[key]
    if not isinstance(v, dict):
        raise TerrainConfigError(f"{src}: field '{key}' must be a mapping, got {v!r}")
    return v


def _int(d, key, lo, hi, src, prefix="", default=None) -> int:
    v = d.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        req = "required; " if v is None else ""
        raise TerrainConfigError(
            f"{src}: field '{prefix}{key}' {req}must be an integer in [{lo}, {hi}], got {v!r}")
    return v


def _float(d, key, lo, hi, src, prefix="", default=None, open_low=False) -> float:
    v = d.get(key, default)
    ok = (not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
          and (lo < v if open_low else lo <= v) and v <= hi)
    if not ok:
        req = "required; " if v is None else ""
        rng = f"{'(' if open_low else '['}{lo}, {hi}]"
        raise TerrainConfigError(
            f"{src}: field '{prefix}{key}' {req}must be a number in {rng} metres"
            f"{' (paper units)' if prefix + key == 'rocks.height' else ''}, got {v!r}")
    return float(v)


def _radius(rocks: dict, src: str) -> list[float]:
    v = rocks.get("radius", _ROCK_DEFAULTS["radius"])
    ok = (isinstance(v, (list, tuple)) and len(v) == 2
          and all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v)
          and 0.01 <= v[0] <= v[1] <= 1.0)
    if not ok:
        raise TerrainConfigError(
            f"{src}: field 'rocks.radius' must be [min, max] metres with "
            f"0.01 <= min <= max <= 1.0, got {v!r}")
    return [float(v[0]), float(v[1])]
