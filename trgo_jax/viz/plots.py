"""Matplotlib figures of a sweep (Agg backend: files only, no display needed).

- `plot_fronts`: the final fronts of the strategies of one (terrain, algorithm), as in the
  paper's Figs. 5, 7 and 8 (x = St, y = 1/Wv; red Random, black PlatData, green Tr-GO).
- `plot_curves`: population means of both objectives and the hypervolume against cumulative
  evaluations, as in the paper's Fig. 9, with Tr-GO's benchmark as a blue dashed line.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trgo_jax.pareto import best_by_rank_crowding  # noqa: E402

COLORS = {"random": "tab:red", "platdata": "black", "trgo": "tab:green", "mutation": "tab:purple",
          "best_of_k": "tab:orange", "trgo_lean": "tab:olive", "trgo_surrogate": "tab:cyan",
          "trgo_nearest": "tab:brown", "trgo_identity": "tab:pink"}  # tab:blue: the benchmark line
LABELS = {"random": "Random", "platdata": "PlatData", "trgo": "Tr-GO"}

# A figure is written as a palette PNG: white and TINTS tints of each colour the plots draw with
# (the strategies', the benchmark's blue, black text, the grey grid), each pixel the nearest
# entry. A third of a full-colour PNG's size, and a line or marker of any of those colours keeps
# its exact colour at every opacity on white.
INKS = tuple(dict.fromkeys((*COLORS.values(), "tab:blue", "black", "tab:gray")))
TINTS = 22


def _palette() -> np.ndarray:
    from matplotlib.colors import to_rgb

    levels = np.arange(1, TINTS + 1) / TINTS
    ink = 1.0 - np.array([to_rgb(c) for c in INKS])
    return np.concatenate([np.ones((1, 3)), (1.0 - levels[None, :, None] * ink[:, None, :]).reshape(-1, 3)])


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Write ``fig`` to the PNG ``path`` at ``dpi`` with the plots' palette (above), and close it."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    drawn = np.asarray(Image.open(buf).convert("RGB")).astype(np.uint32)
    h, w = drawn.shape[:2]
    # the nearest entry of each distinct colour drawn (a few thousand), then of each pixel
    colours, pixels = np.unique((drawn[..., 0] << 16 | drawn[..., 1] << 8 | drawn[..., 2]).ravel(),
                                return_inverse=True)
    rgb = np.stack([colours >> 16, (colours >> 8) & 255, colours & 255], -1).astype(np.float32) / 255.0
    palette = _palette().astype(np.float32)
    nearest = ((rgb[:, None, :] - palette[None]) ** 2).sum(-1).argmin(1).astype(np.uint8)
    img = Image.fromarray(nearest[pixels].reshape(h, w), "P")
    img.putpalette(np.round(palette * 255).astype(np.uint8).ravel().tolist())
    path = Path(path)
    img.save(path, optimize=True)
    return path


def best_by_sorting(F: np.ndarray, k: int) -> np.ndarray:
    """The best k rows of F (N, 2) by non-dominated rank, then crowding distance, ranked in
    float32 as NSGA-II ranks them (numpy: a report draws without JAX)."""
    F = np.asarray(F)
    return F[best_by_rank_crowding(F.astype(np.float32), min(k, F.shape[0]))]


def plot_fronts(path: Path, fronts: dict[str, list[np.ndarray]], title: str = "", best: int = 100, *,
                penalty: float) -> Path:
    """fronts: strategy -> list of final F (N, 2), one per seed. Points with an objective >=
    ``penalty``, the evaluator's value for a failed gait (``Evaluator.penalty``), are left out
    and counted in the legend."""
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for strategy, Fs in fronts.items():
        pts, dropped = [], 0
        for F in Fs:
            B = best_by_sorting(F, best)
            ok = np.all(B < penalty, axis=1)
            dropped += int((~ok).sum())
            pts.append(B[ok])
        P = np.concatenate(pts) if pts else np.zeros((0, 2))
        label = f"{LABELS.get(strategy, strategy)} ({len(Fs)} seed{'s' if len(Fs) != 1 else ''}"
        label += f", {dropped} failed)" if dropped else ")"
        ax.scatter(P[:, 1], P[:, 0], s=14, facecolors="none", edgecolors=COLORS.get(strategy, None),
                   label=label, alpha=0.8)
    ax.set_xlabel(F2_LABEL)
    ax.set_ylabel(F1_LABEL)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


# St adds acceleration standard deviations (m/s^2, divided by 50) to roll and pitch RMS (rad);
# Wv mixes speed (m/s) with a heading score in [0, 1], so 1/Wv is in s/m on a straight walk
F2_LABEL = "stability St (f2: m/s² / 50 + rad; lower is better)"
F1_LABEL = "1 / walking velocity Wv (f1: ≈ s/m; lower is better)"


def y_scale(values, ratio: float = 30.0) -> str:
    """"log" when positive values span more than `ratio` (the first generations' fallen gaits,
    charged the penalty, would flatten the rest of a linear axis), else "linear"."""
    v = np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in values]) if len(values) else np.zeros(0)
    v = v[np.isfinite(v)]
    if v.size == 0 or np.any(v <= 0):
        return "linear"
    return "log" if v.max() / v.min() > ratio else "linear"


def plot_curves(path: Path, curves: dict[str, list[dict]], title: str = "",
                benchmark: dict | None = None) -> Path:
    """curves: strategy -> list of per-seed histories (dicts of arrays: evals, f1_mean, f2_mean, hv).

    Thin lines: single seeds; thick line: median over seeds (seeds share the evaluation counts
    of a strategy up to the initial population's, so the median is taken per generation and
    drawn at the median evaluations).
    """
    panels = (("f2_mean", "population mean of " + F2_LABEL), ("f1_mean", "population mean of " + F1_LABEL),
              ("hv", "hypervolume (fixed reference point; higher is better)"))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for ax, (key, label) in zip(axes, panels):
        for strategy, hs in curves.items():
            color = COLORS.get(strategy, None)
            n = min(len(h[key]) for h in hs)
            for h in hs:
                ax.plot(h["evals"], h[key], color=color, lw=0.6, alpha=0.35)
            med_x = np.median(np.stack([np.asarray(h["evals"][:n]) for h in hs]), axis=0)
            med_y = np.median(np.stack([np.asarray(h[key][:n]) for h in hs]), axis=0)
            ax.plot(med_x, med_y, color=color, lw=2, label=LABELS.get(strategy, strategy))
        if benchmark is not None and key in benchmark:
            ax.axhline(benchmark[key], color="tab:blue", ls="--", lw=1.2, label="Tr-GO benchmark")
        scale = "linear" if key == "hv" else y_scale([h[key] for hs in curves.values() for h in hs])
        ax.set_yscale(scale)
        ax.set_xlabel("evaluations (simulated episodes)")
        ax.set_ylabel(label + (" (log scale)" if scale == "log" else ""))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
