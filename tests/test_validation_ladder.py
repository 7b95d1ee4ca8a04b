"""The ladder report's arithmetic and sections, on constructed records and stand-in methods.

Known inputs, known outputs: the verdict cells of neighbouring rungs, the split of the
theory-to-MD gap into the three approximations (with its error propagation, shared records
included), the density-slope fit, real PNGs from the new charts, and the quick pipeline on
stand-ins whose ladder shifts are set by hand (tests/test_validation_report.py).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from needlebath.validation import charts
from needlebath.validation.ladder import (K_AGREE, PAIRS, attribute, density_slope, pair_cell, split_carrier,
                                          split_density, verdict, verdict_matrix)
from needlebath.validation.suite import run_validation

from helpers import DENSITY_T, RECOLLISION_R, RECOLLISION_T, TINY


def _rec(gT, eT, gR, eR):
    return {"status": "ok", "gamma_T": gT, "gamma_T_err": eT, "gamma_R": gR, "gamma_R_err": eR}


# --- verdict columns ----------------------------------------------------------------------

def test_pair_cell_reads_agree_within_k_or_the_difference():
    lower = _rec(0.50, 0.004, 0.40, 0.0)
    upper = _rec(0.51, 0.003, 0.40, 0.001)  # γT: +0.01 over a combined 0.005: +2.0σ, +2.00 %
    assert pair_cell(upper, lower) == f"agree within k={K_AGREE:g}: γT +2.00% (+2.0σ), γR +0.00% (+0.0σ)"
    far = _rec(0.51, 0.003, 0.38, 0.001)    # γR: -0.02 over 0.001: -20σ, -5.00 %
    assert pair_cell(far, lower) == "differ: γT +2.00% (+2.0σ), γR -5.00% (-20.0σ)"
    assert pair_cell(None, lower) == "-" and pair_cell(upper, {"status": "failed", "gamma_T": None}) == "-"


def test_verdict_compares_neighbouring_rungs_only():
    # each rung 2 error bars above the one below it: every pair agrees, though theory and MD
    # are 6 error bars apart (a pair that differs by three approximations is not judged)
    recs = {"theory": _rec(0.50, 0.0, 0.40, 0.0), "dsmc": _rec(0.502, 0.001, 0.40, 0.001),
            "encounter": _rec(0.504, 0.0, 0.40, 0.0), "md": _rec(0.506, 0.001, 0.40, 0.001)}
    text, worst = verdict(recs)
    assert text.startswith("agree") and worst == pytest.approx(2.0)
    recs["md"] = _rec(0.52, 0.001, 0.40, 0.001)                       # MD − encounter: +16σ
    text, worst = verdict(recs)
    assert text.startswith("differ: MD − encounter γT") and worst == pytest.approx(16.0)
    text, _ = verdict(dict(recs, encounter=None))                     # no rung isolates MD − DSMC
    assert "encounter missing" in text and "MD" not in text.split(";")[0]


# --- attribution ------------------------------------------------------------------------------

def test_attribution_splits_the_gap_with_known_shares_and_errors():
    recs = {"theory": _rec(0.50, 0.0, 0.5, 0.0), "dsmc": _rec(0.51, 0.001, 0.5, 0.001),
            "encounter": _rec(0.55, 0.002, 0.5, 0.001), "md": _rec(0.60, 0.003, 0.5, 0.001)}
    a = attribute([recs], "gamma_T")
    assert a["total"] == pytest.approx(0.10) and a["total_err"] == pytest.approx(0.003)
    assert [p["approximation"] for p in a["parts"]] == [n for _, _, n in PAIRS]
    assert [p["share"] for p in a["parts"]] == pytest.approx([0.1, 0.4, 0.5])
    assert sum(p["diff"] for p in a["parts"]) == pytest.approx(a["total"], abs=1e-15)
    # linear propagation, worked by hand: f1 = (D - Th)/(M - Th) has dD = 10, dM = -1, ...
    assert [p["share_err"] for p in a["parts"]] == pytest.approx(
        [math.sqrt(1e-4 + 9e-6), math.sqrt(4e-4 + 1e-4 + 1.44e-4), 0.025])
    assert a["parts"][1]["err"] == pytest.approx(math.hypot(0.002, 0.001))


def test_attribution_counts_a_shared_record_once():
    th, d, e = _rec(0.50, 0.0, 0.5, 0.0), _rec(0.51, 0.001, 0.5, 0.001), _rec(0.55, 0.002, 0.5, 0.001)
    scenes_ = [{"theory": th, "dsmc": d, "encounter": e, "md": _rec(0.60, 0.003, 0.5, 0.001)},
               {"theory": th, "dsmc": d, "encounter": e, "md": _rec(0.62, 0.003, 0.5, 0.001)}]
    a = attribute(scenes_, "gamma_T")
    assert a["total"] == pytest.approx(0.22)
    assert [p["share"] for p in a["parts"]] == pytest.approx([0.02 / 0.22, 0.08 / 0.22, 0.12 / 0.22])
    # the same encounter and DSMC records in both scenes: their errors add linearly, not in quadrature
    assert a["parts"][1]["err"] == pytest.approx(2 * math.hypot(0.002, 0.001))
    assert a["parts"][2]["err"] == pytest.approx(math.hypot(0.003, 0.003, 2 * 0.002))
    assert a["total_err"] == pytest.approx(math.hypot(0.003, 0.003))
    assert attribute([dict(scenes_[0], md=None)], "gamma_T") is None


def test_aligned_attribution_adds_gaps_of_both_signs():
    up = {"theory": _rec(0.50, 0.0, 0.5, 0.0), "dsmc": _rec(0.51, 0.001, 0.5, 0.001),
          "encounter": _rec(0.55, 0.002, 0.5, 0.001), "md": _rec(0.60, 0.003, 0.5, 0.001)}
    down = {"theory": _rec(0.50, 0.0, 0.5, 0.0), "dsmc": _rec(0.49, 0.001, 0.5, 0.001),
            "encounter": _rec(0.45, 0.002, 0.5, 0.001), "md": _rec(0.40, 0.003, 0.5, 0.001)}
    none = {r: _rec(0.5, 0.001 if r != "theory" else 0.0, 0.5, 0.0) for r in up}   # no gap: left out
    plain = attribute([up, down], "gamma_T")
    assert plain["total"] == pytest.approx(0.0, abs=1e-15)              # the plain sum cancels
    a = attribute([up, down, none], "gamma_T", align=True)
    assert a["scenes"] == 2 and a["total"] == pytest.approx(0.20) and a["total_rel"] == pytest.approx(0.20)
    assert [p["share"] for p in a["parts"]] == pytest.approx([0.1, 0.4, 0.5])
    assert attribute([none], "gamma_T", align=True) is None


# --- the density slope ----------------------------------------------------------------------

def test_density_slope_recovers_an_exact_line_and_honours_n_max():
    n = [0.01, 0.1, 0.3, 1.0]
    y = [0.8 - 0.05 * x for x in n[:3]] + [0.5]          # the last point is off the line and beyond n_max
    f = density_slope(n, y, [0.002] * 4, 0.8, 0.001, n_max=0.3)
    assert f["slope"] == pytest.approx(-0.05) and f["intercept"] == pytest.approx(0.8)
    assert f["chi2"] == pytest.approx(0.0, abs=1e-18) and f["dof"] == 2 and f["densities"] == n[:3]


def test_density_slope_two_points_error_by_hand():
    f = density_slope([0.2], [0.81], [0.004], 0.80, 0.003, n_max=1.0)
    assert f["slope"] == pytest.approx(0.05) and f["slope_err"] == pytest.approx(math.hypot(0.003, 0.004) / 0.2)
    assert density_slope([], [], [], 0.8, 0.001, 1.0) is None
    assert density_slope([0.1], [0.8], [0.0], 0.8, 0.001, 1.0) is None


def test_density_slope_error_bar_covers_the_true_slope():
    rng = np.random.default_rng(20261215)
    n = np.array([0.01, 0.03, 0.1, 0.3])
    err = np.array([0.003, 0.004, 0.003, 0.005])
    inside, z = [], []
    for _ in range(400):
        limit = 0.7 + 0.002 * rng.normal()
        y = 0.7 + 0.04 * n + err * rng.normal(size=n.size)
        f = density_slope(n, y, err, limit, 0.002, n_max=0.3)
        inside.append(abs(f["slope"] - 0.04) <= f["slope_err"])
        z.append(f["intercept_minus_limit"])
    # 68.3 % of the fits within one error bar; 400 fits: binomial sd 2.3 %, k = 4
    assert abs(np.mean(inside) - 0.683) <= 4 * 0.023
    # the MD extrapolates to the limit here, so (y0 - limit) in its own error bars is N(0, 1):
    # sd of the sample sd over 400 fits ~ 1/sqrt(800) = 0.035, k = 4 (dividing by the
    # intercept's error alone, which ignores that the limit is a fitted point, gave sd 0.43)
    assert abs(np.std(z) - 1.0) <= 4 * 0.035


# --- charts -----------------------------------------------------------------------------------

def test_ladder_charts_write_real_pngs(tmp_path):
    import matplotlib.image as mpimg

    fig, axes = charts.new_figure(1, 2, size=(13, 5))
    charts.density_breakdown({"density": [0.01, 0.1, 1.0], "value": [0.70, 0.71, 0.74], "err": [0.01] * 3},
                             quantity="gamma_R", encounter=(0.70, 0.002), contact=(0.76, 0.001), theory=0.765,
                             overlap_density=1.2, fit={"intercept": 0.70, "slope": 0.04, "slope_err": 0.01,
                                                       "n_max": 0.3}, ax=axes[0, 0])
    charts.value_map([[0.3, 5.0]], [0.1, 1.0], [0.9], xlabel="m/M", cbar_label="%", notes=[["a", "b"]],
                     mark=[[True, False]], ax=axes[0, 1])
    for name, obj in (("two.png", fig),
                      ("res.png", charts.ladder_residuals({"density": {"x": [0.5], "rel": [1.0], "rel_err": [0.5]}},
                                                          quantity="gamma_T", xlabel="alpha"))):
        path = tmp_path / name
        path.write_bytes(charts.png_bytes(obj))
        img = mpimg.imread(path)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300
        assert img[..., :3].std() > 0.05  # not a blank canvas


# --- the pipeline on stand-ins ----------------------------------------------------------------

#: Stand-ins cost nothing, so their error bars can be tiny: the shifts set by hand are sharp.
SHARP = dataclasses.replace(TINY, dsmc_collisions=10**9, md_collisions=10**9, enc_collisions=10**9,
                            validity_collisions=10**9, md_density=0.1, densities=(0.01, 0.1, 0.3, 1.0),
                            needle_densities=(0.01, 0.1, 0.3))


def test_quick_pipeline_on_stand_ins_shows_the_ladder(fakes, tmp_path):  # noqa: F811
    run_validation(SHARP, tmp_path, seed=5, workers=1, leave_out=[("md", "relax")])  # no stand-in for it
    md = (tmp_path / "report.md").read_text()
    for text in ("Gaussian ansatz (DSMC − theory)", "recollisions (encounter − contact DSMC)",
                 "density (MD − encounter)", "Summary by study", "split by approximation",
                 "The leading density correction", "Where the paper's equation holds in the dilute limit",
                 "against the encounter limit", "The encounter solver over (alpha, m/M)", "encounter DSMC (n L^2 = 0.1)"):
        assert text in md, text
    for name in ("fig2.png", "density_breakdown.png", "density_diagnostics.png", "validity_mass_ratio.png",
                 "validity_inertia.png", "work_precision_dilute.png", "map_encounter_mass_ratio.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG", name
    res = json.loads((tmp_path / "results.json").read_text())
    # nothing broke; the one note: the stand-in MD measures no arrivals, so no density split
    assert [n.split(":")[0] for n in res["notes"]] == ["density split"], res["notes"]
    # every DSMC record names its operator, the contact default included
    ops = {r["operator"] for st in res["studies"].values() for r in st["points"] if r.get("method") == "dsmc"}
    assert ops == {"contact", "encounter"}
    assert all("operator" in r for st in res["studies"].values() for r in st["points"] if r.get("method") == "dsmc")
    row = next(v for v in res["verdict"] if v["study"] == "fig2" and v["scene"].startswith("alpha=0.5,"))
    assert row["encounter − DSMC"].startswith("differ") and row["MD − encounter"].startswith("differ")
    assert row["DSMC − theory"].startswith("agree")
    # fig2's gamma_T gap, summed over alpha = 0.5, 0.9, 1: recollisions 0.01 (1 - alpha) -> 0.006,
    # density 0.02 n at n = 0.1 -> 0.006; the stand-in theory is exact: shares 0, 1/2, 1/2
    att = res["attribution"]["fig2"]["gamma_T"]
    shares = {p["approximation"]: p for p in att["parts"]}
    for name, want in (("Gaussian ansatz", 0.0), ("recollisions", 0.5), ("density", 0.5)):
        assert abs(shares[name]["share"] - want) <= 4 * shares[name]["share_err"] + 1e-3, (name, shares[name])  # k = 4
    gR = {p["approximation"]: p for p in res["attribution"]["fig2"]["gamma_R"]["parts"]}
    assert abs(gR["recollisions"]["share"] - 1.0) <= 4 * gR["recollisions"]["share_err"] + 1e-3
    # the density slope: MD - encounter = 0.02 n in gamma_T, 0 in gamma_R
    for s in res["density_slopes"]:
        want = DENSITY_T if s["quantity"] == "gamma_T" else 0.0
        assert abs(s["fit"]["slope"] - want) <= 4 * s["fit"]["slope_err"] + 1e-6, s  # k = 4
    # the validity map: contact and encounter differ by 0.03 (1 - alpha) in gamma_R: never within 1 %
    # at alpha = 0.5 (3 %), and at alpha = 0.9 by 0.3 % (0.003 / 0.95), within
    cells = res["validity"]["mass_ratio"]["cells"]
    assert {c["restitution"]: c["within_one_percent"] for c in cells} == {0.5: False, 0.9: True}
    assert "alpha = 0.9" in res["validity"]["mass_ratio"]["headline"]
    assert res["work_precision_dilute"]["least_cpu"]["1%"] is not None
    assert RECOLLISION_T and RECOLLISION_R  # the constants the expectations above are built from


# --- the verdict figure's grid ----------------------------------------------------------------

def _needle(density, **recs):
    return {"scene": {"restitution": 0.5, "mass_ratio": 1.0, "inertia": 1 / 12, "density": density},
            "recs": recs, "cells": [f"n={density:g}"]}


def test_verdict_matrix_holds_signed_percent_and_within_k_marks():
    th, d = _rec(0.50, 0.0, 0.40, 0.0), _rec(0.505, 0.001, 0.401, 0.001)
    e = _rec(0.50, 0.0, 0.401, 0.0)
    rows = [_needle(0.1, theory=th, dsmc=d, encounter=e, md=_rec(0.52, 0.004, 0.397, 0.002)),
            _needle(0.3, theory=th, dsmc=d, encounter=e, md=None),
            _needle(1.0, theory=th, dsmc=d, encounter=e, md={"status": "failed", "gamma_T": None})]
    m = verdict_matrix(rows)
    assert [(c.quantity, c.approximation, c.parts) for c in m.columns] == [
        ("gamma_T", "Gaussian ansatz", ()), ("gamma_T", "recollisions", ()), ("gamma_T", "density", ()),
        ("gamma_R", "Gaussian ansatz", ()), ("gamma_R", "recollisions", ()), ("gamma_R", "density", ())]
    assert m.scenes == ("n=0.1", "n=0.3", "n=1") and m.k == K_AGREE and m.breaks == ()
    want = [  # (value %, err %, sigma, within): upper − lower over the lower value, by hand
        (1.0, 0.2, 5.0, False),                       # DSMC − theory γT: +0.005 ± 0.001 on 0.50
        (-0.5 / 0.505, 0.1 / 0.505, -5.0, False),     # encounter − DSMC γT: -0.005 ± 0.001 on 0.505
        (4.0, 0.8, 5.0, False),                       # MD − encounter γT: +0.02 ± 0.004 on 0.50
        (0.25, 0.25, 1.0, True),                      # DSMC − theory γR: +0.001 ± 0.001 on 0.40
        (0.0, 0.1 / 0.401, 0.0, True),                # encounter − DSMC γR: 0 ± 0.001
        (-0.4 / 0.401, 0.2 / 0.401, -2.0, True)]      # MD − encounter γR: -0.004 ± 0.002 on 0.401
    for j, (value, err, sigma, within) in enumerate(want):
        (c,) = m.cells[0][j]
        assert (c.value, c.err, c.sigma) == pytest.approx((value, err, sigma), rel=1e-9, abs=1e-12), j
        assert c.within is within and c.missing == "", j
    for i, why in ((1, "no MD"), (2, "MD failed")):   # the MD column of each quantity, and only it
        assert [cell[0].missing for cell in m.cells[i]] == ["", "", why, "", "", why]
        assert math.isnan(m.cells[i][2][0].value) and not m.cells[i][2][0].within


def test_verdict_matrix_splits_the_density_column_where_a_row_carries_the_split():
    th, d, e = _rec(0.50, 0.0, 0.40, 0.0), _rec(0.50, 0.001, 0.40, 0.001), _rec(0.50, 0.001, 0.40, 0.001)
    split = {"bath": {"gamma_T": {"value": 0.015, "err": 0.001}, "gamma_R": {"value": -0.002, "err": 0.001}},
             "overlap": {"gamma_T": {"value": 0.005, "err": 0.002}},               # no overlap of γR
             "correlation": {"gamma_T": {"value": -0.004, "err": 0.001}}}
    rows = [_needle(0.1, theory=th, dsmc=d, encounter=e, md=_rec(0.52, 0.001, 0.398, 0.001)),
            dict(_needle(0.3, theory=th, dsmc=d, encounter=e, md=_rec(0.52, 0.001, 0.398, 0.001)), split=split),
            dict(_needle(0.1, theory=th, dsmc=d, encounter=e, md=_rec(0.51, 0.001, 0.40, 0.001)),
                 scene={"restitution": 0.9, "mass_ratio": 1.0, "inertia": 1 / 12, "density": 0.1})]
    m = verdict_matrix(rows)
    assert [c.parts for c in m.columns] == [(), (), ("bath", "overlap", "correlation")] * 2
    assert m.breaks == (2,)                           # a new needle starts at the third row
    bath, over, corr = m.cells[1][2]                  # γT: 0.015 ± 0.001, 0.005 ± 0.002, -0.004 ± 0.001 on 0.50
    assert (bath.value, bath.err, bath.sigma, bath.within) == pytest.approx((3.0, 0.2, 15.0, False))
    assert (over.value, over.err, over.sigma, over.within) == pytest.approx((1.0, 0.4, 2.5, True))
    assert (corr.value, corr.sigma, corr.within) == pytest.approx((-0.8, -4.0, False))
    bath, over, corr = m.cells[1][5]                  # γR: -0.002 ± 0.001 on 0.40; overlap and correlation missing
    assert (bath.value, bath.sigma, bath.within) == pytest.approx((-0.5, -2.0, True))
    assert over.missing == "no overlap" and corr.missing == "no correlation"
    (whole,) = m.cells[0][2]                          # no split: the whole MD − encounter, 0.02 ± hypot(0.001, 0.001)
    assert (whole.value, whole.sigma) == pytest.approx((4.0, 0.02 / math.hypot(0.001, 0.001)))
    gone = verdict_matrix([dict(rows[1], recs=dict(rows[1]["recs"], encounter=None))])
    assert [c.missing for c in gone.cells[0][2]] == ["no encounter DSMC"] * 3


def test_verdict_grid_draws_sub_columns_marks_and_missing_cells():
    th, d, e = _rec(0.50, 0.0, 0.40, 0.0), _rec(0.50, 0.001, 0.40, 0.001), _rec(0.55, 0.001, 0.40, 0.001)
    split = {p: {q: {"value": 0.01, "err": 0.001} for q in ("gamma_T", "gamma_R")}
             for p in ("bath", "overlap", "correlation")}
    rows = [dict(_needle(0.1, theory=th, dsmc=d, encounter=e, md=_rec(0.57, 0.001, 0.42, 0.001)), split=split),
            _needle(0.3, theory=th, dsmc=d, encounter=e, md=None)]
    ax = charts.verdict_grid(verdict_matrix(rows), vmax=3.0)
    cells = {p.get_gid(): p for p in ax.patches if (p.get_gid() or "").startswith("cell")}
    marks = {p.get_gid() for p in ax.patches if (p.get_gid() or "").startswith("within")}
    # 2 rows x (2 whole columns + the density column) x 2 quantities; the split row's density in three thirds
    assert len(cells) == 2 * 2 * 3 + 2 * 2
    for j in (2, 5):
        assert all(cells[f"cell 0 {j} {p}"].get_width() == pytest.approx(1.0) for p in range(3))
        assert cells[f"cell 1 {j} 0"].get_width() == pytest.approx(3.0) and cells[f"cell 1 {j} 0"].get_hatch() == "xx"
    # within k = 3: DSMC − theory (0 σ in γT and γR) and encounter − DSMC in γR, in both rows; nothing else
    assert marks == {f"within {i} {j} 0" for i in (0, 1) for j in (0, 3, 4)}
    texts = [t.get_text() for t in ax.texts]
    # encounter − DSMC γT: +0.05 on 0.50 over hypot(0.001, 0.001); a part: 0.01 on 0.55 over 0.001
    assert texts.count("no MD") == 2 and "+10.0% 35.4σ" in texts and "+1.82% 10.0σ" in texts
    assert "≈ +0.00% 0.0σ" in texts
    bar = ax.figure.axes[-1]
    assert "clipped at ±3 %" in bar.get_ylabel()
    assert charts.png_bytes(ax)[:4] == b"\x89PNG"


def test_density_split_from_hand_made_records():
    """total = MD − encounter, bath = fed − encounter, remainder = MD − fed; the fed value's
    error with its inputs' in quadrature; the carrier is the larger part resolved at k = 3."""
    def rec(t, et, r, er):
        return {"status": "ok", "gamma_T": t, "gamma_T_err": et, "gamma_R": r, "gamma_R_err": er}
    md, enc, fed = rec(0.52, 0.003, 0.40, 0.004), rec(0.55, 0.004, 0.45, 0.003), rec(0.535, 0.002, 0.448, 0.002)
    sp = split_density(md, enc, fed, {"gamma_T": 0.0015, "gamma_R": 0.0})
    assert sp["total"]["gamma_T"] == pytest.approx({"value": -0.03, "err": 0.005})
    assert sp["bath"]["gamma_T"] == pytest.approx({"value": -0.015, "err": math.sqrt(0.002**2 + 0.0015**2 + 0.004**2)})
    assert sp["remainder"]["gamma_T"] == pytest.approx({"value": -0.015, "err": math.sqrt(0.003**2 + 0.0025**2)})
    assert sp["bath"]["gamma_R"]["value"] == pytest.approx(-0.002) and sp["remainder"]["gamma_R"]["value"] == \
        pytest.approx(-0.048)
    # gamma_T: bath -0.015 ± 0.0047 (3.2σ) and remainder -0.015 ± 0.0039 (3.8σ): both resolved, the larger |value|
    assert split_carrier(sp, "gamma_T") in ("bath", "remainder")
    assert split_carrier(sp, "gamma_R") == "remainder"          # -0.048 ± 0.0045 against -0.002 ± 0.0036
    sp["remainder"]["gamma_R"]["err"] = 0.1
    assert split_carrier(sp, "gamma_R") == "neither resolved"
    assert split_density(md, enc, dict(fed, status="failed"), {}) is None
    assert sp["overlap"] is None and sp["correlation"] is None     # no overlap-only MD record


def test_density_split_into_four_parts_with_the_overlap_only_md():
    """overlap = overlap-only − encounter, correlation = MD − overlap-only − bath: bath + overlap
    + correlation = total and overlap + correlation = remainder (to rounding); errors of
    independent records in quadrature; the carrier is the largest resolved of the three."""
    def rec(t, et, r, er):
        return {"status": "ok", "gamma_T": t, "gamma_T_err": et, "gamma_R": r, "gamma_R_err": er}
    md, enc, fed = rec(0.52, 0.003, 0.40, 0.004), rec(0.55, 0.004, 0.45, 0.003), rec(0.535, 0.002, 0.448, 0.002)
    ovl = rec(0.50, 0.002, 0.452, 0.001)
    sp = split_density(md, enc, fed, {"gamma_T": 0.0015, "gamma_R": 0.0}, ovl)
    assert sp["overlap"]["gamma_T"] == pytest.approx({"value": -0.05, "err": math.hypot(0.002, 0.004)})
    assert sp["correlation"]["gamma_T"]["value"] == pytest.approx(0.52 - 0.50 - 0.535 + 0.55)
    assert sp["correlation"]["gamma_T"]["err"] == pytest.approx(math.sqrt(0.003**2 + 0.002**2 + 0.002**2 + 0.0015**2
                                                                          + 0.004**2))
    for q in ("gamma_T", "gamma_R"):
        parts = sum(sp[p][q]["value"] for p in ("bath", "overlap", "correlation"))
        assert parts == pytest.approx(sp["total"][q]["value"], abs=1e-15)
        assert sp["overlap"][q]["value"] + sp["correlation"][q]["value"] == pytest.approx(
            sp["remainder"][q]["value"], abs=1e-15)
    # gamma_T: bath -0.015(4.7e-3) 3.2σ, overlap -0.05(4.5e-3) 11σ, correlation +0.035 7σ: overlap carries it
    assert split_carrier(sp, "gamma_T") == "overlap"
