"""Which octave counts Webots' Perlin terrain generator can build, by its table lookups.

    python -m benchmarks.webots_octaves                       # the table for 50 x 50 and 128 x 128 grids
    python -m benchmarks.webots_octaves --dims 50,128,513 --out benchmarks/results/webots_octaves

Webots' ``UnevenTerrain`` PROTO (cyberbotics/webots, projects/objects/floors/protos/
UnevenTerrain.proto) sums octaves o = 0 .. n-1 of gradient noise at ``(x 2^o, y 2^o)`` with weight
0.5^o, for grid points x = i / xDimension, y = j / yDimension. Each lattice corner (gx, gy) is
hashed through a permutation table of 256 shuffled values stored twice (512 entries, 1-based in
the Lua templates of releases up to R2021b):

    inner = (gx mod 128 * 2^o) + 1,    outer = perm[inner] + (gy mod 128 * 2^o) + 1

and ``perm[outer]`` picks the gradient. A Lua table read past its last entry gives nil, and the
next arithmetic on it raises an error, so the template, and with it the terrain, fails as soon as
one lookup passes entry 512. Since R2021c the template is JavaScript and refuses
``perlinNOctaves`` of 10 or more before any lookup: it prints an error and uses the default, 3.

This module evaluates the two indices at every lattice corner the grid visits, for each octave
count, with no Webots code: ``inner`` depends on the grid alone; ``outer`` on the permutation's
values at the visited ``inner`` entries, so it is given for the best case (every value 1: fails
for any permutation) and the worst case (a value of 256 visited: fails for some permutations).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

TABLE = 512  # entries of the permutation table: 256 values, stored twice
PERLIN_SIZE = 128  # the period at octave 0 (``per``), doubled every octave


def corners(dim: int, o: int) -> np.ndarray:
    """The lattice coordinates visited along one axis at octave o: floor(t 2^o) and that + 1
    for t = k / dim, k = 0 .. dim - 1."""
    base = np.floor(np.arange(dim) / dim * 2.0 ** o).astype(np.int64)
    return np.unique(np.concatenate([base, base + 1]))


def fail_share(octaves: int, x_dim: int, y_dim: int, n_perm: int = 2000, seed: int = 0) -> float:
    """The share of ``n_perm`` uniformly random permutations (seeded) for which some lookup of
    the terrain passes the table: the chance that a randomSeed's terrain cannot be built."""
    rng = np.random.default_rng(seed)
    perms = np.argsort(rng.random((n_perm, 256)), axis=1) + 1  # (P, 256): values 1..256
    table = np.concatenate([perms, perms], axis=1)  # (P, 512), entry k at column k - 1
    fails = np.zeros(n_perm, bool)
    for o in range(octaves):
        per = PERLIN_SIZE * 2 ** o
        inner = corners(x_dim, o) % per + 1
        gy_max = int((corners(y_dim, o) % per).max())
        if inner.max() > TABLE:
            return 1.0
        fails |= table[:, inner - 1].max(axis=1) + gy_max + 1 > TABLE
    return float(fails.mean())


def lookups(octaves: int, x_dim: int, y_dim: int) -> dict:
    """The largest 1-based indices a terrain of ``octaves`` octaves on an x_dim x y_dim grid
    reads, over its octaves, and whether they pass the table: ``inner_max``, ``outer_max_best``
    (perm values of 1), ``outer_max_worst`` (a perm value of 256), ``fails_always`` (some index
    is past the table whatever the permutation), ``fails_possibly`` (past it for some
    permutations)."""
    inner_max = outer_best = outer_worst = 0
    for o in range(octaves):
        per = PERLIN_SIZE * 2 ** o
        gx, gy = corners(x_dim, o), corners(y_dim, o)
        inner_max = max(inner_max, int((gx % per).max()) + 1)
        gy_max = int((gy % per).max())
        outer_best = max(outer_best, 1 + gy_max + 1)
        outer_worst = max(outer_worst, 256 + gy_max + 1)
    return {"octaves": octaves, "x_dim": x_dim, "y_dim": y_dim, "inner_max": inner_max,
            "outer_max_best": outer_best, "outer_max_worst": outer_worst,
            "fails_always": inner_max > TABLE or outer_best > TABLE,
            "fails_possibly": inner_max > TABLE or outer_worst > TABLE,
            "fail_share": fail_share(octaves, x_dim, y_dim)}


def markdown(rows: list[dict], command: str) -> str:
    lines = ["# Webots' Perlin terrain: the octave counts whose table lookups fit", "",
             f"`{command}`. Largest 1-based index each octave count reads from the 512-entry "
             "permutation table (the hashing is in the docstring of benchmarks/webots_octaves.py), "
             "for the best and the worst permutation. In the Lua templates (up to R2021b) a read past the table fails "
             "the template, so no terrain is built; from R2021c the template resets 10 or more "
             "octaves to 3.", "",
             "'Share': of 2,000 random permutations (seeded), those for which a lookup passes the "
             "table.", "",
             "| octaves | grid | inner index, max | outer index, max (best / worst permutation) | Lua template fails | share of seeds that fail | R2021c and later |",
             "| ---: | --- | ---: | --- | --- | ---: | --- |"]
    for r in rows:
        share = r["fail_share"]
        lua = "every seed" if share == 1.0 else ("some seeds" if share > 0 else "no")
        js = "reset to 3" if r["octaves"] >= 10 else "as given"
        lines.append(f"| {r['octaves']} | {r['x_dim']} x {r['y_dim']} | {r['inner_max']} | "
                     f"{r['outer_max_best']} / {r['outer_max_worst']} | {lua} | {r['fail_share']:.3f} | {js} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--octaves", default="3,5,6,8,9,10,11", help="comma-separated octave counts")
    p.add_argument("--dims", default="50,128", help="grid sizes (square grids: xDimension = yDimension)")
    p.add_argument("--out", default=None, help="write OUT.md and OUT.json")
    args = p.parse_args(argv)
    octs = [int(v) for v in args.octaves.split(",") if v.strip()]
    dims = [int(v) for v in args.dims.split(",") if v.strip()]
    if not octs or min(octs) < 1 or not dims or min(dims) < 2:
        p.error("--octaves must be integers >= 1 and --dims integers >= 2")
    rows = [lookups(o, d, d) for d in dims for o in octs]
    command = "python -m benchmarks.webots_octaves" + ("" if not argv else " " + " ".join(argv))
    text = markdown(rows, command)
    print(text)
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.with_suffix(".md").write_text(text)
        out.with_suffix(".json").write_text(json.dumps({"command": command, "rows": rows}, indent=1))
    return rows


if __name__ == "__main__":
    main()
