"""Analysis figures (trgo_jax.viz.analysis_plots): the plotted data read back from the figures,
and the written PNGs read back as images."""

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from trgo_jax.study.core.cell import load_cells
from test_analysis import cell, fixed_target_cells
from trgo_jax.study.analyse import analysis, quality
from trgo_jax.viz import analysis_plots
from trgo_jax.viz.plots import COLORS

QUICK = Path(__file__).resolve().parents[1] / "experiments" / "results" / "quick"


def test_ecdf_figure_plots_each_strategys_ecdf():
    rows = analysis.fixed_target_runtimes(fixed_target_cells(), grid=[0, 25, 30, 50, 60])
    fig = analysis_plots.ecdf_figure(rows, "E1", "nsga2")
    assert [ax.get_title() for ax in fig.axes] == ["stability: mean <= 2", "velocity: mean <= 2", "hypervolume: hv >= -2"]
    for ax, obj in zip(fig.axes, ("stability", "velocity", "hypervolume")):
        lines = {ln.get_label().split(" (")[0]: ln for ln in ax.get_lines()}
        assert set(lines) == {"Random", "Tr-GO"}  # the placebo row has no curve
        for label, strategy in (("Random", "random"), ("Tr-GO", "trgo")):
            r = next(r for r in rows
                     if (r["strategy"], r["objective"], r["placebo"]) == (strategy, obj, False))
            np.testing.assert_array_equal(lines[label].get_xdata(), [0, 25, 30, 50, 60])
            np.testing.assert_allclose(lines[label].get_ydata(), r["ecdf"])
            assert lines[label].get_drawstyle() == "steps-post"
        if obj != "hypervolume":
            np.testing.assert_allclose(lines["Random"].get_ydata(), [0, 0, 2 / 3, 2 / 3, 2 / 3])


def test_anytime_figure_plots_median_and_band():
    cells = [cell("random", s, [1.0, 1.0, 1.0], hv=[c, c + 1, c + 2]) for s, c in enumerate([1.0, 2.0, 3.0])]
    rows = quality.anytime_curves(cells, grid=np.array([0, 10, 15, 20, 25, 30, 40]), n_boot=300)
    r = rows[0]
    fig = analysis_plots.anytime_figure(rows, "E1", "nsga2")
    ax = fig.axes[0]
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_xdata(), r["grid"])
    np.testing.assert_array_equal(line.get_ydata(), [np.nan, 2, 2, 3, 3, 4, np.nan])
    (band,) = ax.collections
    y = band.get_paths()[0].vertices[:, 1]
    ok = np.isfinite(r["lo"])
    assert y.min() == r["lo"][ok].min() and y.max() == r["hi"][ok].max()
    assert r["hi"][ok].max() > r["lo"][ok].max()  # a band, not a line


def test_write_analysis_plots_on_a_committed_run(tmp_path):
    cells = load_cells(QUICK)
    runtimes = analysis.fixed_target_runtimes(cells)
    curves = quality.anytime_curves(cells, n_boot=200)
    out = analysis_plots.write_analysis_plots(tmp_path, runtimes, curves, dpi=50)
    pairs = {(c.terrain, c.algorithm) for c in cells}
    assert set(out) == {(t, a, k) for t, a in pairs for k in ("ecdf", "anytime")}
    green = np.array(to_rgb(COLORS["trgo"]))
    for (terrain, alg, kind), path in out.items():
        assert path == tmp_path / f"{terrain}__{alg}__{kind}.png"
        img = imread(path)[..., :3]
        assert img.shape[:2] == ((200, 750) if kind == "ecdf" else (200, 300))  # figsize x dpi, 3 panels
        # Tr-GO's curve is drawn in its colour (the anytime band is a lighter tint of it)
        assert np.any(np.all(np.abs(img - green) < 0.02, axis=-1)), (terrain, alg, kind)
