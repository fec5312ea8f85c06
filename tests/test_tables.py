"""Markdown tables of the study analysis (trgo_jax.study.analyse.tables, quality_tables, sections): quantiles
with infinities, and the tables' cells read back for synthetic studies with known answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from test_analysis import BG, cell, fixed_target_cells, k_slower_cells
from test_quality import quality_cells
from trgo_jax.study.analyse import analysis, quality, quality_tables, sections, tables


def parse(md: str) -> tuple[list[str], list[list[str]]]:
    """(header, body cells) of the first Markdown table in md; every line has the header's width."""
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    split = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
    assert all(len(r) == len(split[0]) for r in split), "ragged table"
    assert set(lines[1]) <= {"|", "-"}
    return split[0], split[2:]


def row_of(md: str, **cols) -> dict[str, str]:
    header, body = parse(md)
    hits = [dict(zip(header, r)) for r in body if all(dict(zip(header, r))[k] == v for k, v in cols.items())]
    assert len(hits) == 1, (cols, hits)
    return hits[0]


def test_quantile_keeps_infinity_a_value():
    assert tables.quantile([1.0, 3.0], 0.5) == 2.0
    assert tables.quantile([1.0, math.inf], 0.5) == math.inf
    assert tables.quantile([1.0, 2.0, math.inf], 0.5) == 2.0
    assert tables.quantile([1.0, 2.0, math.inf], 0.75) == math.inf
    assert tables.quantile([math.inf, math.inf], 0.25) == math.inf
    assert tables.quantile([math.nan, 4.0], 0.5) == 4.0
    assert math.isnan(tables.quantile([], 0.5))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=30), st.floats(0, 1))
def test_quantile_matches_numpy_on_finite_values(xs, q):
    assert tables.quantile(xs, q) == pytest.approx(np.quantile(xs, q), rel=1e-9, abs=1e-9)


def test_table3_markdown_cells():
    rows = analysis.paired_table3(k_slower_cells(3, 6), BG, directions=("paper", "reversed"))
    md = tables.table3_markdown(rows, "E1")
    header, body = parse(md)
    assert len(body) == 12  # 2 objectives x (slow, Random, placebo) x 2 directions
    slow = row_of(md, strategy="slow", objective="velocity (1/Wv)", benchmark="Tr-GO's")
    for col in ("ratio, evaluations", "ratio, generations", "ratio, wall time"):
        assert slow[col] == "3.00× [3.00×, 3.00×]"
    got = [slow[c] for c in ("A12", "Cliff's δ", "p", "p (Holm)", "verdict")]
    assert got == ["1.00", "+1.00 large", "0.0312", "0.25", "inconclusive"]  # 8 tests at 1/32 in the table
    assert slow["equivalent within ±25%? [95% CI of the ratio]"] == "no (p 1) [3.00×, 3.00×]"
    assert slow["benchmark mean"] == "0.25"  # these cells record no walking-only means
    own = row_of(md, strategy="slow", objective="velocity (1/Wv)", benchmark="its own")
    # reversed: slow's own level at BG (at 3n + 3n evaluations), which Tr-GO meets at generation 1
    # (n + n); the ratio is Tr-GO / slow, and the interval is shown the same way round
    assert own["ratio, generations"] == own["ratio, evaluations"] == "0.33× [0.33×, 0.33×]"
    assert own["equivalent within ±25%? [95% CI of the ratio]"] == "no (p 1) [0.33×, 0.33×]"
    plc = row_of(md, strategy="A/A placebo: Tr-GO i vs i+1", objective="stability (St)", benchmark="Tr-GO's")
    assert (plc["ratio, generations"], plc["p (Holm)"]) == ("1.00× [1.00×, 1.00×]", "n/a")
    assert plc["verdict"] == "equivalent"
    assert md.split("\n\n")[1].startswith("Costs charged:")
    free = tables.table3_markdown(analysis.paired_table3(k_slower_cells(3, 6), BG, view="uncharged"), "E1")
    assert free.split("\n\n")[1].startswith("Costs not charged:")
    # k BG generations of n = 10..15 evaluations: 9 n, median 112.5, quartiles 101.25 and 123.75
    assert row_of(free, strategy="slow", objective="stability (St)")["evaluations"] == "112 [101, 124]"
    assert "no rows" in tables.table3_markdown(rows, "E9")


def test_budget_decided_row_shows_no_p_value():
    from test_analysis import budget_cells

    rows = analysis.fixed_target_runtimes(budget_cells(), reference="random", target_fn=lambda by, key: 0.5)
    md = tables.fixed_target_markdown(rows, "E1", reference="Random")
    r = row_of(md, strategy="costly", objective="velocity (1/Wv)")
    assert r["p"] == "none: costly >= 525 > random max 300" and r["p (Holm)"] == "not in family"
    assert (r["A12"], r["verdict"]) == ("1.00", "decided by budget")
    assert row_of(md, strategy="cheap", objective="velocity (1/Wv)")["p (Holm)"] == "0.0137"  # 7 × 2^-9


def test_fixed_target_markdown_cells():
    md = tables.fixed_target_markdown(analysis.fixed_target_runtimes(fixed_target_cells()), "E1")
    r = row_of(md, strategy="Random", objective="stability (St)")
    assert (r["target"], r["censored"], r["evaluations to target"]) == ("≤ 2", "1/3", "30 [30, ∞]")
    assert (r["A12"], r["p"], r["p (Holm)"], r["verdict"]) == ("0.33", "1", "1", "inconclusive")
    assert r["at the target"] == "n/a"  # not recorded in these cells
    t = row_of(md, strategy="Tr-GO", objective="stability (St)")
    assert (t["censored"], t["evaluations to target"], t["p"], t["verdict"]) == ("0/3", "50 [50, 50]", "", "")
    plc = row_of(md, strategy="A/A placebo: Tr-GO i vs i+1", objective="stability (St)")
    assert (plc["censored"], plc["p (Holm)"]) == ("", "n/a")
    hv = row_of(md, strategy="Random", objective="hypervolume (hv)")
    assert hv["target"] == "≥ -2.00" and hv["at the target"] == ""
    walking = ([1.5, 1.6, 1.7], [0.5, 0.75, 0.9])
    cells = [cell(s, k, [4.0, 3.0, 2.0], walking=walking) for s in ("trgo", "random") for k in range(3)]
    md = tables.fixed_target_markdown(analysis.fixed_target_runtimes(cells, target_fn=lambda by, key: 3.0), "E1")
    assert row_of(md, strategy="Random", objective="velocity (1/Wv)")["at the target"] == "walking 1.6, 25% penalised"


def test_hv_budget_markdown_cells():
    from test_quality import budget_hv_cells

    md = quality_tables.hv_budget_markdown(quality.hv_at_budget(budget_hv_cells(), n_boot=100), "E1")
    r = row_of(md, strategy="Random", at="equal budget, 60")
    assert (r["charged evaluations"], r["verdict"]) == ("60 [60, 60]", "better")
    assert r["equivalent within ±0.02? [95% CI of the difference]"].startswith("no (p 1) [+0.1")
    e = row_of(md, strategy="Random", at="end of run")
    assert e["verdict"] == "worse" and e["HV (rescaled)"].startswith("0.55")
    assert row_of(md, strategy="A/A placebo: Tr-GO i vs i+1", at="end of run")["verdict"] == "equivalent"


def test_anytime_markdown_cells():
    cells = [cell("random", s, [1.0, 1.0, 1.0], hv=[c, c + 1, c + 2]) for s, c in enumerate([1.0, 2.0, 3.0])]
    cells += [cell("trgo", s, np.ones(5), hv=np.full(5, 7.0), init=20) for s in range(2)]
    rows = quality.anytime_curves(cells, grid=np.array([0, 10, 15, 20, 25, 30, 60]), n_boot=200)
    md = quality_tables.anytime_markdown(rows, "E1", fractions=(0.5, 1.0))
    r, t = row_of(md, strategy="Random"), row_of(md, strategy="Tr-GO")
    assert r["common budget"] == t["common budget"] == "30"  # Random's last generation
    assert r["at 0.5 × common"].startswith("2 [") and r["at 1 × common"].startswith("4 [")
    assert t["at 0.5 × common"] == "–"  # Tr-GO's initial population costs 20 evaluations
    assert t["at 1 × common"] == "7 [7, 7]"


def test_front_quality_markdown_cells():
    md = quality_tables.front_quality_markdown(quality.front_quality(quality_cells(), penalty=100.0), "E1")
    header, _ = parse(md)
    assert header[-5:] == ["HV vs Tr-GO", "HV within ±0.02? [95% CI]", "HV verdict", "IGD+ vs Tr-GO", "IGD+ verdict"]
    p = row_of(md, strategy="PlatData")
    assert p["penalised"] == "50% [50%, 50%]"
    assert (p["1/Wv (walking)"], p["St (walking)"]) == ("2 [2, 2]", "0.4 [0.4, 0.4]")
    assert p["HV within ±0.02? [95% CI]"].startswith("yes") and p["HV verdict"] == "equivalent"
    r = row_of(md, strategy="Random")
    assert r["HV vs Tr-GO"] == "A12 0.00 (large), p 0.0312 → 0.125" and r["HV verdict"] == "inconclusive"
    t = row_of(md, strategy="Tr-GO")
    assert t["IGD+"] == "0 [0, 0]" and t["HV vs Tr-GO"] == ""
    plc = row_of(md, strategy="A/A placebo: Tr-GO i vs i+1")
    assert plc["HV (normalised)"] == "" and plc["IGD+ vs Tr-GO"] == "A12 0.50 (negligible), p 1 → n/a"


def test_terrain_section_of_a_committed_run(tmp_path):
    from pathlib import Path

    from trgo_jax.study.core.cell import load_cells
    from trgo_jax.viz.analysis_plots import write_analysis_plots

    root = Path(__file__).resolve().parents[1] / "experiments" / "results" / "quick"
    cells, sources = load_cells(root), load_cells(root, "source")
    parts = sections.build_study(cells, 2, sources=sources, n_boot=100)
    plots = write_analysis_plots(tmp_path, parts["runtimes"], parts["curves"], dpi=30)
    note = sections.source_note(cells, sources)
    md = sections.terrain_section("E2", **parts, plots=plots, sources_text=note)
    headings = [ln for ln in md.splitlines() if ln.startswith("#")]
    assert [h.split(":")[0] for h in headings] == [
        "### Fixed targets", "### Fixed targets", "### Table III, paired by seed", "### Table III, paired by seed",
        "### Table III, paired by seed", "### Hypervolume at equal charged evaluations and at the end",
        "### Anytime curves", "### Final populations"]
    assert tables.fixed_target_markdown(parts["runtimes"], "E2") in md
    assert tables.table3_markdown(parts["table3"], "E2") in md
    assert tables.table3_markdown(parts["table3_share"], "E2") in md
    assert quality_tables.front_quality_markdown(parts["quality"], "E2") in md
    assert md.count(note) == 2  # under each source-share table
    for alg in ("nsga2", "mopso"):
        for kind in ("ecdf", "anytime"):
            assert f"(plots/E2__{alg}__{kind}.png)" in md
    assert "E1__" not in md
    assert sections.terrain_section("E9", **parts) == ""
    only = sections.terrain_section("E2", quality=parts["quality"], level=2)
    assert only.startswith("## Final populations") and "plots/" not in only
    with pytest.raises(ValueError, match="parts among"):
        sections.terrain_section("E2", tables=[])
