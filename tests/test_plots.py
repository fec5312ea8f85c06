"""Report plots (trgo_jax.viz.plots): the objective panels' axis scale, and a real PNG written."""

import numpy as np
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


def test_plot_curves_writes_a_png(tmp_path):
    evals = np.arange(1, 11) * 200
    h = {"evals": evals, "f1_mean": np.geomspace(60, 1.6, 10), "f2_mean": np.geomspace(40, 0.2, 10),
         "hv": np.linspace(227, 231, 10)}
    path = plots.plot_curves(tmp_path / "c.png", {"random": [h, h], "trgo": [h]}, "E1",
                             benchmark={"f2_mean": 0.3, "f1_mean": 2.0})
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
