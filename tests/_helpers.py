"""Checks that several test modules share: a written PNG read back as a drawn plot, a Rerun
recording read back as rows per entity, and two run folders holding the same numbers."""

from collections import Counter
from pathlib import Path

import numpy as np
import rerun as rr
from matplotlib.colors import to_rgb
from matplotlib.image import imread


def plot_pixels(path, size=None, min_ink: float = 0.02, min_colours: int = 16) -> np.ndarray:
    """The pixels (H, W, 3) in [0, 1] of the PNG at ``path``, checked to be a drawn plot: ``size``
    (H, W) when given (figsize x dpi), more than ``min_ink`` of the pixels not white, and at least
    ``min_colours`` distinct colours (a blank or single-colour image has one or two)."""
    img = imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4), f"{path}: not an RGB(A) image, shape {img.shape}"
    rgb = img[..., :3]
    if size is not None:
        assert rgb.shape[:2] == tuple(size), f"{path}: {rgb.shape[:2]} pixels, expected {tuple(size)}"
    ink = float(np.mean(np.any(rgb < 0.98, axis=-1)))
    assert ink > min_ink, f"{path}: {ink:.1%} of the pixels drawn"
    colours = len(np.unique(np.round(rgb * 255).astype(np.uint8).reshape(-1, 3), axis=0))
    assert colours >= min_colours, f"{path}: {colours} distinct colours"
    return rgb


def shows_colour(rgb: np.ndarray, colour, min_pixels: int = 5, tol: float = 0.03) -> bool:
    """Whether at least ``min_pixels`` pixels of ``rgb (H, W, 3)`` are ``colour`` (any matplotlib
    colour) laid over white with an opacity of 1/2 or more: thin antialiased lines and
    translucent markers never show the pure colour."""
    ink = 1.0 - np.asarray(to_rgb(colour))  # a pixel of opacity a over white is 1 - a * ink
    drawn = 1.0 - rgb
    a = drawn @ ink / (ink @ ink)
    off = np.linalg.norm(drawn - a[..., None] * ink, axis=-1)
    return int(((a >= 0.5) & (a <= 1.0 + tol) & (off < tol)).sum()) >= min_pixels


def rrd_rows(path) -> dict[str, int]:
    """Entity path -> rows logged under it in the recording at ``path`` (static rows under
    ``entity + ':static'``), read with Rerun's own reader."""
    rows: Counter = Counter()
    for chunk in rr.chunk.RrdReader(path).stream():
        rows[chunk.entity_path + (":static" if chunk.is_static else "")] += chunk.num_rows
    return dict(rows)


def numbers(folder) -> dict:
    """Every array of every result file of a run folder, except wall times and the info record
    (which holds them)."""
    out = {}
    for sub in ("source", "cells"):
        for p in sorted((Path(folder) / sub).glob("*.npz")):
            with np.load(p) as z:
                out[f"{sub}/{p.name}"] = {k: z[k] for k in z.files if k not in ("hist_wall_s", "info")}
    return out


def assert_same_numbers(a, b) -> None:
    na, nb = numbers(a), numbers(b)
    assert sorted(na) == sorted(nb)
    for name in na:
        assert sorted(na[name]) == sorted(nb[name]), name
        for k in na[name]:
            assert np.array_equal(na[name][k], nb[name][k]), (name, k)
