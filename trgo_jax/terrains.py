"""Terrains: Perlin hills (Webots' octave meaning) and rocks baked into one heightfield grid.

Every terrain is one ``GRID x GRID`` heightfield spanning ``[-half_size, half_size]^2`` metres,
so that swapping terrains never changes an array shape (MJX never recompiles). Terrains are data:
one YAML file per named terrain under ``terrains/`` (see ``docs/terrains.md`` for the fields,
``trgo_jax.terrain_config`` for their checks and defaults).

Grid convention (MuJoCo ``hfield``): ``heights[r, c]`` is the elevation at
``x = -half + c * cell``, ``y = -half + r * cell`` with ``cell = 2 * half / (GRID - 1)``: the column
index runs along +x and the row index along +y, row 0 at -y. MuJoCo stores hfield elevation
row-major, ``data[r * ncol + c]``, and its collider and renderer place vertex ``(r, c)`` at
``(c * dx - size[0], r * dy - size[1])`` (``engine_collision_convex.c``, ``engine_vis_visualize.c``);
``tests/test_terrains.py`` checks this with ``mj_ray`` on an asymmetric field. (Only PNG files
are flipped by MuJoCo when loaded, so that the image's top row lies at +y; we never use PNG.)

Heights and placement: ``heights`` is >= 0 with its minimum at 0 and is the world z of the
surface when the hfield's zero level sits at world z = 0 (``trgo_jax.robots.hexapod.build_model`` places
it so, with a fixed elevation range); ``height_at`` returns that z, bilinear. The robot starts at
the centre, on ``start_height`` (the surface height there; 0 for flat ground and rocks, whose
start zone is clear). ``max_height`` (at least 1 mm) is the z-size an hfield with its base at
the minimum would need.

Perlin octaves (Webots' ``UnevenTerrain.perlinNOctaves``): the surface is the fractal sum
``sum_{o < n} 0.5^o * perlin(2^o * u, 2^o * v)`` over unit coordinates ``u, v in [0, 1]`` across
the field, so octave ``o`` has ``2^o`` lattice cells across the terrain: 3 octaves have features
down to a quarter of the field, 5 octaves down to a sixteenth. As Webots does, the height is the
YAML ``hills.amplitude`` (metres) times that sum, sampled at the grid nodes, with no
re-normalisation to a fixed peak-to-peak height: every octave adds relief, so more octaves make a
rougher terrain. Octaves finer than the grid (``2^o > GRID - 1``, i.e. o >= 7: lattice cells
below 4.7 cm) are sampled, not filtered, as Webots samples them on its own grid: each adds
aliased, grid-scale roughness of amplitude at most ``0.5^o`` of octave 0. Octaves 10 and 11 add
under 0.1 % of the amplitude each, so 11 octaves differ from 8 by less than 1 % of the amplitude
(Webots' own proto, R2021c and later, rejects ``perlinNOctaves >= 10`` and resets it to 3; here
they are accepted up to 12 and mean exactly the sum above).

Rocks: half-ellipsoid domes ``z = H * sqrt(1 - (d / R)^2)`` with footprint radius ``R`` uniform
in ``rocks.radius`` (metres) and height ``H`` uniform in ``[0, rocks.height * height_scale]``
(paper units times metres per unit; ``terrain_config.ROCK_HEIGHT_SCALE`` by default).
Overlapping rocks merge (maximum, not sum), so the field never exceeds the largest rock height.
No rock footprint enters the clear disc of radius ``rocks.clear_radius`` around the start, so
the robot starts on flat ground.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import yaml

from trgo_jax.terrain_config import HALF_SIZE, MAX_HEIGHT, TerrainConfigError, check_range, validate

GRID = 128
"""Rows = columns of every terrain's heightfield."""
MIN_HFIELD_HEIGHT = 1e-3
"""Floor for ``Terrain.max_height`` (m): MuJoCo needs a positive hfield z-size even when flat."""


def _terrain_dir() -> Path:
    """The folder of the named terrains' YAML files: the repository's ``terrains/``, installed
    as the package ``trgo_jax.terrain_data`` (setup.py; in an editable install, the checkout's
    folder itself), or that folder of a checkout on ``PYTHONPATH`` that was not installed."""
    from importlib.resources import files

    try:
        return Path(str(files("trgo_jax.terrain_data")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "terrains"


TERRAIN_DIR = _terrain_dir()
"""Where ``load(name)`` looks for ``NAME.yaml``."""


@dataclasses.dataclass(frozen=True, eq=False)
class Terrain:
    """One heightfield terrain.

    name: file stem of its YAML. half_size: m, the field spans [-half_size, half_size]^2.
    heights: (GRID, GRID) float32 metres, read-only, >= 0 with minimum 0; heights[r, c] at
    y = -half + r*cell, x = -half + c*cell. config: the resolved YAML (defaults filled in;
    shared by the cache, do not mutate).
    """

    name: str
    half_size: float
    heights: np.ndarray
    config: dict

    def __repr__(self) -> str:
        n = self.heights.shape[0]
        return (f"Terrain(name={self.name!r}, half_size={self.half_size:g} m, grid {n} x {n}, "
                f"relief {float(self.heights.max()):.3f} m)")

    @property
    def cell(self) -> float:
        """Grid spacing in metres (same along x and y)."""
        return 2.0 * self.half_size / (GRID - 1)

    @property
    def max_height(self) -> float:
        """hfield z-size in metres: the highest point above the minimum, at least 1 mm."""
        return max(float(self.heights.max()), MIN_HFIELD_HEIGHT)

    @property
    def start_height(self) -> float:
        """Surface height at the start point (the centre), metres."""
        return float(self.height_at(0.0, 0.0))

    def height_at(self, x, y) -> np.ndarray:
        """Surface z at (x, y) metres (scalars or arrays), bilinear in the grid.

        Points outside the field take the nearest edge value. MuJoCo collides against two
        triangles per cell, which differ from bilinear by a fraction of a cell's height change.
        """
        col = np.clip((np.asarray(x, np.float64) + self.half_size) / self.cell, 0.0, GRID - 1)
        row = np.clip((np.asarray(y, np.float64) + self.half_size) / self.cell, 0.0, GRID - 1)
        c0 = np.minimum(np.floor(col).astype(np.int64), GRID - 2)
        r0 = np.minimum(np.floor(row).astype(np.int64), GRID - 2)
        fc, fr = col - c0, row - r0
        h = self.heights.astype(np.float64)
        z = ((1 - fr) * ((1 - fc) * h[r0, c0] + fc * h[r0, c0 + 1])
             + fr * ((1 - fc) * h[r0 + 1, c0] + fc * h[r0 + 1, c0 + 1]))
        return z


def available() -> list[str]:
    """Names of the terrains under ``terrains/``, sorted."""
    return sorted(p.stem for p in TERRAIN_DIR.glob("*.yaml"))


def load(name_or_path: str | Path) -> Terrain:
    """Load a terrain by name (``terrains/NAME.yaml``) or by path to a YAML file (cached)."""
    s = str(name_or_path)
    if isinstance(name_or_path, Path) or s.endswith((".yaml", ".yml")) or "/" in s or "\\" in s:
        path = Path(s).expanduser().resolve()
        if not path.is_file():
            raise FileNotFoundError(f"terrain file not found: {path}")
    else:
        path = TERRAIN_DIR / f"{s}.yaml"
        if not path.is_file():
            raise TerrainConfigError(
                f"unknown terrain {s!r}; available: {', '.join(available())} "
                f"(or pass a path to a YAML file)")
    return _load_path(str(path.resolve()))


@functools.lru_cache(maxsize=64)
def _load_path(path: str) -> Terrain:
    try:
        raw = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as e:
        raise TerrainConfigError(f"{path}: not valid YAML: {e}") from e
    return from_config(raw if raw is not None else {}, name=Path(path).stem, src=path)


def from_config(raw: dict, name: str = "custom", src: str | None = None) -> Terrain:
    """A terrain from the mapping a terrain YAML holds (fields in ``docs/terrains.md``); errors
    name ``src`` (default: ``name``) and the field."""
    src = src or name
    cfg = validate(raw, src)
    heights = generate(cfg)
    check_range(heights, cfg, src)
    heights.setflags(write=False)
    return Terrain(name=name, half_size=cfg["half_size"], heights=heights, config=cfg)


def from_array(heights, half_size: float = HALF_SIZE, name: str = "array") -> Terrain:
    """A terrain from a ``(GRID, GRID)`` array of surface heights in metres (``heights[r, c]`` at
    ``y = -half + r*cell``, ``x = -half + c*cell``), shifted so that its minimum is 0."""
    h = np.asarray(heights, dtype=np.float64)
    if h.shape != (GRID, GRID):
        raise TerrainConfigError(f"{name}: heights must have shape ({GRID}, {GRID}), got {h.shape}")
    if not np.all(np.isfinite(h)):
        raise TerrainConfigError(f"{name}: heights must be finite")
    if not (isinstance(half_size, (int, float)) and 0.5 <= half_size <= 20.0):
        raise TerrainConfigError(f"{name}: half_size must be a number in [0.5, 20.0] metres, got {half_size!r}")
    h = (h - h.min()).astype(np.float32)
    if h.max() > MAX_HEIGHT:
        raise TerrainConfigError(f"{name}: the heights span {h.max():.3f} m, more than the {MAX_HEIGHT} m "
                                 "the model's heightfield holds")
    h.setflags(write=False)
    return Terrain(name=name, half_size=float(half_size), heights=h,
                   config={"description": "from an array", "half_size": float(half_size)})


def generate(cfg: dict) -> np.ndarray:
    """Heights (GRID, GRID) float32 metres, minimum 0, from a validated config."""
    half, seed = cfg["half_size"], cfg["seed"]
    h = np.zeros((GRID, GRID))
    if "hills" in cfg:
        h += cfg["hills"]["amplitude"] * fbm(cfg["hills"]["octaves"], seed)
    if "rocks" in cfg:
        r = cfg["rocks"]
        rocks = place_rocks(np.random.default_rng([seed, 1]), r["count"], r["radius"],
                            r["height"] * r["height_scale"], r["clear_radius"], half)
        h += rock_field(rocks, half)
    return (h - h.min()).astype(np.float32)


def fbm(octaves: int, seed: int, n: int = GRID) -> np.ndarray:
    """Webots' fractal sum: sum_{o<octaves} 0.5^o perlin(2^o u, 2^o v) on an (n, n) grid.

    Row index along v, column along u, both over [0, 1] inclusive. Octave o draws its lattice
    gradients from ``default_rng([seed, 0, o])``, so octaves nest: n and n + 1 octaves share
    the first n.
    """
    u = np.linspace(0.0, 1.0, n)
    return sum(0.5 ** o * perlin(u, u, 2 ** o, np.random.default_rng([seed, 0, o]))
               for o in range(octaves))


def perlin(u: np.ndarray, v: np.ndarray, cells: int, rng: np.random.Generator) -> np.ndarray:
    """2-D gradient (Perlin) noise with ``cells`` lattice cells across [0, 1].

    u: (nu,) columns, v: (nv,) rows, in [0, 1]. Unit gradients at random angles on the
    (cells + 1)^2 lattice, quintic fade 6t^5 - 15t^4 + 10t^3 (as Webots). Returns (nv, nu);
    zero at lattice points, |value| < 1.
    """
    ang = rng.uniform(0.0, 2.0 * np.pi, size=(cells + 1, cells + 1))
    gx, gy = np.cos(ang), np.sin(ang)
    X, Y = np.asarray(u)[None, :] * cells, np.asarray(v)[:, None] * cells
    i0 = np.minimum(np.floor(X).astype(np.int64), cells - 1)
    j0 = np.minimum(np.floor(Y).astype(np.int64), cells - 1)
    fx, fy = X - i0, Y - j0

    def corner(di, dj):
        j, i = j0 + dj, i0 + di
        return gx[j, i] * (fx - di) + gy[j, i] * (fy - dj)

    sx = fx * fx * fx * (fx * (6 * fx - 15) + 10)
    sy = fy * fy * fy * (fy * (6 * fy - 15) + 10)
    bottom = corner(0, 0) + sx * (corner(1, 0) - corner(0, 0))
    top = corner(0, 1) + sx * (corner(1, 1) - corner(0, 1))
    return bottom + sy * (top - bottom)


def place_rocks(rng: np.random.Generator, count: int, radius: tuple[float, float],
                max_height: float, clear_radius: float, half: float) -> np.ndarray:
    """(count, 4) rocks as (x, y, R, H) metres: centres uniform on the field, R uniform in
    ``radius``, H uniform in [0, max_height]; candidates whose footprint meets the clear disc
    at the centre are redrawn."""
    out = np.empty((0, 4))
    while len(out) < count:
        k = 2 * (count - len(out)) + 8
        xy = rng.uniform(-half, half, size=(k, 2))
        R = rng.uniform(radius[0], radius[1], size=k)
        H = rng.uniform(0.0, max_height, size=k)
        ok = np.hypot(xy[:, 0], xy[:, 1]) >= clear_radius + R
        out = np.concatenate([out, np.column_stack([xy, R, H])[ok]])
    return out[:count]


def rock_field(rocks: np.ndarray, half: float) -> np.ndarray:
    """(GRID, GRID) metres: the maximum over half-ellipsoid domes H*sqrt(1 - (d/R)^2)."""
    g = np.linspace(-half, half, GRID)
    field = np.zeros((GRID, GRID))
    cell = g[1] - g[0]
    for x, y, R, H in rocks:
        # Only touch the rock's bounding box of grid nodes.
        c0, c1 = np.searchsorted(g, [x - R - cell, x + R + cell])
        r0, r1 = np.searchsorted(g, [y - R - cell, y + R + cell])
        d2 = (g[None, c0:c1] - x) ** 2 + (g[r0:r1, None] - y) ** 2
        dome = H * np.sqrt(np.clip(1.0 - d2 / (R * R), 0.0, None))
        np.maximum(field[r0:r1, c0:c1], dome, out=field[r0:r1, c0:c1])
    return field
