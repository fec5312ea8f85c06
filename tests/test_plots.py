"""Report plots (trgo_jax.viz.plots): the objective panels' axis scale, the fronts' failed gaits
left out, and the written PNGs read back as images."""

import numpy as np
import pytest
from _helpers import plot_pixels, shows_colour
from hypothesis import given, strategies as st

from trgo_jax.viz import plots


def test_y_scale_reference_cases():
    penalised = [np.array([60.0, 9.0, 0.3, 0.25]), np.array([0.2, 0.21])]  # fallen gaits at 100 in gen 0
    assert plots.y_scale(penalised) == "log"
    assert plots.y_scale([np.array([1.5, 1.7, 2.6])]) == "linear"
    assert plots.y_scale([np.array([0.0, 50.0])]) == "linear"  # log cannot show 0
    assert plots.y_scale([np.array([np.nan, 0.1, 1.0])]) == "linear"  # NaN left out: ratio 10
    assert plots.y_scale([np.array([np.nan, 0.1, 10.0])], ratio=30) == "log"  # ratio 100
    assert plots.y_scale([]) == "linear"


@given(st.lists(st.floats(1e-3, 1e3), min_size=1, max_size=20), st.floats(1.5, 100))
def test_y_scale_is_log_exactly_when_the_span_exceeds_the_ratio(xs, ratio):
    v = np.array(xs)
    assert plots.y_scale([v], ratio) == ("log" if v.max() / v.min() > ratio else "linear")
    assert plots.y_scale([v * 7.0], ratio) == plots.y_scale([v], ratio)  # scale-free


def test_plot_curves_draws_each_strategy_and_the_benchmark(tmp_path):
    evals = np.arange(1, 11) * 200
    h = {"evals": evals, "f1_mean": np.geomspace(60, 1.6, 10), "f2_mean": np.geomspace(40, 0.2, 10),
         "hv": np.linspace(227, 231, 10)}
    path = plots.plot_curves(tmp_path / "c.png", {"random": [h, h], "trgo": [h]}, "E1",
                             benchmark={"f2_mean": 0.3, "f1_mean": 2.0})
    img = plot_pixels(path, size=(440, 1540))  # figsize (14, 4) at 110 dpi
    assert shows_colour(img, plots.COLORS["random"]) and shows_colour(img, plots.COLORS["trgo"])
    assert shows_colour(img, "tab:blue")  # the benchmark line
    alone = plot_pixels(plots.plot_curves(tmp_path / "r.png", {"random": [h]}, "E1"), size=(440, 1540))
    assert shows_colour(alone, plots.COLORS["random"])
    assert not shows_colour(alone, plots.COLORS["trgo"]) and not shows_colour(alone, "tab:blue")


def test_plot_fronts_leaves_out_the_failed_gaits(tmp_path, monkeypatch):
    drawn = []
    monkeypatch.setattr(plots.plt, "close", drawn.append)  # keep the figure to read its points back
    rng = np.random.default_rng(0)
    F = np.column_stack([rng.uniform(1, 4, 12), rng.uniform(0.1, 2, 12)])
    F[:3] = 5.0  # failed gaits, at a penalty other than the default
    path = plots.plot_fronts(tmp_path / "f.png", {"random": [F], "trgo": [F[3:] * 0.5]}, "E1", penalty=5.0)
    (ax,) = drawn[0].axes
    random, trgo = ax.collections
    assert np.array_equal(np.sort(random.get_offsets()[:, 1]), np.sort(F[3:, 0]))  # x = f2, y = f1
    assert len(trgo.get_offsets()) == 9
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["Random (1 seed, 3 failed)", "Tr-GO (1 seed)"]
    monkeypatch.undo()
    plots.plt.close(drawn[0])
    img = plot_pixels(path, size=(495, 605))  # figsize (5.5, 4.5) at 110 dpi
    assert shows_colour(img, plots.COLORS["random"]) and shows_colour(img, plots.COLORS["trgo"])
    with pytest.raises(TypeError, match="penalty"):
        plots.plot_fronts(tmp_path / "g.png", {"random": [F]})  # the evaluator's penalty is not guessed


def test_figures_are_written_with_the_plots_palette(tmp_path):
    """Palette PNGs: every colour a plot draws with keeps its exact colour at full and half
    opacity, and the file is smaller than the full-colour PNG of the same figure."""
    from PIL import Image

    def figure():
        fig, ax = plots.plt.subplots(figsize=(4, 3))
        for i, colour in enumerate(plots.INKS):
            for alpha in (1.0, 0.5):
                ax.plot([0, 1], [i + alpha / 3] * 2, color=colour, lw=4, alpha=alpha)
        ax.plot(np.linspace(0, 1, 200), np.sin(np.linspace(0, 20, 200)), color="tab:green", lw=0.6)
        ax.grid(alpha=0.3)
        return fig

    fig = figure()
    fig.savefig(tmp_path / "full.png", dpi=110)
    plots.plt.close(fig)
    path = plots.save_figure(figure(), tmp_path / "palette.png")
    assert Image.open(path).mode == "P" and len(Image.open(path).getpalette()) // 3 <= 256
    img = plot_pixels(path, size=(330, 440))
    assert all(shows_colour(img, c, min_pixels=50) for c in plots.INKS)
    assert path.stat().st_size < (tmp_path / "full.png").stat().st_size
    assert len(plots._palette()) == 1 + len(plots.INKS) * plots.TINTS <= 256
