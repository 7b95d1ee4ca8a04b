"""The report's atlas check (``validation/studies/atlas_check.py``): z and coverage against numbers
worked out by hand, the scenes it leaves out, the path without an atlas, and its place in the
report and in results.json.

The atlas is a stand-in: the theory at every node (the ratio spline is then 1 everywhere, so the
atlas gives the theory at any needle), relative node error bars 0.003 and a measured interpolation
error 0.004, so that predict's stated error bar in the dilute limit is 0.005 gamma (3-4-5). The
runs are fabricated records whose values sit a chosen number of combined error bars from the
atlas: with a run error bar of 0.012 gamma the combined one is 0.013 gamma.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from needlebath import Scene, theory
from needlebath.validation import atlas as A
from needlebath.validation import budget
from needlebath.validation.points import Point, point_key
from needlebath.validation.predict import DensityLaw, atlas_answer, predict
from needlebath.validation.studies import Study, atlas_check
from needlebath.validation.suite import analyse

NODE, INTERP, RUN = 0.003, 0.004, 0.012
ATLAS_REL = 0.005           # hypot(NODE, INTERP)
COMBINED = 0.013            # hypot(ATLAS_REL, RUN)
#: The needle of the density law best measured (README: gamma_R slope -0.0378(18)).
KNOWN = dict(restitution=0.5, mass_ratio=1.0, inertia=1.0 / 12.0)


def stand_in_atlas(held_out=True) -> A.Atlas:
    a, m, i = np.meshgrid(A.ALPHA_AXIS, A.MASS_RATIOS, A.INERTIAS, indexing="ij")
    th = theory.solve_grid(a, m, i)
    gT, gR = th["gamma_T"], th["gamma_R"]
    err = np.where(a < 1, NODE, 0.0)
    held = {"summary": {"count": 32, "gamma_T": {"excess_relative": INTERP},
                        "gamma_R": {"excess_relative": INTERP}}, "scenes": []} if held_out else None
    return A.Atlas(np.array(A.ALPHA_AXIS), np.log10(A.MASS_RATIOS), np.log10(A.INERTIAS), gT, gR, gT * err, gR * err,
                   np.where(a < 1, 1e6, 0), gT, gR, held, {"version": "stand-in", "seed": 7, "command": "by hand",
                                                           "cpu_seconds": 12.0})


@pytest.fixture(scope="module")
def atlas():
    return stand_in_atlas()


def _theory(scene):
    th = theory.solve(Scene(scene.restitution, mass_ratio=scene.mass_ratio, inertia=scene.inertia))
    return {"gamma_T": th.gamma_T, "gamma_R": th.gamma_R}


def enc(alpha, m=1.0, i=1 / 12, collisions=500_000, **options):
    return Point.make("dsmc", Scene(alpha, mass_ratio=m, inertia=i, density=1.0), operator="encounter",
                      collisions=collisions, replicas=8, **options)


def md(alpha, n, m=1.0, i=1 / 12, collisions=100_000, **options):
    return Point.make("md", Scene(alpha, mass_ratio=m, inertia=i, density=n), collisions=collisions, replicas=16,
                      walls="thermal", **options)


def rec(values, errors, collisions=500_000, status="ok"):
    return {"status": status, "collisions": collisions, **{q: values[q] for q in values},
            **{f"{q}_err": errors[q] for q in errors}}


def dilute_rec(p, zT, zR, collisions=None):
    """A run whose gammas sit zT, zR combined error bars below the stand-in atlas (z = +zT, +zR)."""
    g = _theory(p.scene)
    return rec({"gamma_T": g["gamma_T"] * (1 - COMBINED * zT), "gamma_R": g["gamma_R"] * (1 - COMBINED * zR)},
               {q: RUN * g[q] for q in g}, collisions or p.opts["collisions"])


def study(points, atlas):
    return Study("atlas_check", atlas_check.TITLE, "atlas_check", tuple(points), {"atlas": atlas})


# --- z and coverage -----------------------------------------------------------------------------

def test_z_and_coverage_in_the_dilute_limit_match_the_hand_computed_numbers(atlas):
    # four needles in the atlas range: z = (0.5, -1.5), (2.5, 0.2), (-3.5, 0.95), (0.9, -1.95)
    # |z| <= 1: 0.5, 0.2, 0.95, 0.9 -> 4 of 8; <= 2: also 1.5, 1.95 -> 6 of 8; <= 3: also 2.5 -> 7 of 8;
    # gamma_T alone: 0.5, 0.9 within 1 (2 of 4); gamma_R alone: 0.2, 0.95 within 1, all 4 within 2
    wanted = {enc(0.5): (0.5, -1.5), enc(0.9, m=10.0): (2.5, 0.2), enc(0.3, i=0.25): (-3.5, 0.95),
              enc(0.9, m=0.1): (0.9, -1.95)}
    records = {point_key(p): dilute_rec(p, *z) for p, z in wanted.items()}
    outside = enc(0.5, i=1 / 48)                       # I below the atlas' 1/16
    small_vc = enc(0.5, collapse_speed=0.0025)         # another collapse model: not the atlas' limit
    weaker = enc(0.5, collisions=100_000, repeat=1)    # fewer collisions at the same needle: not used
    failed = enc(0.7)
    records[point_key(outside)] = dilute_rec(outside, 0.0, 0.0)
    records[point_key(small_vc)] = dilute_rec(small_vc, 9.0, 9.0)
    records[point_key(weaker)] = dilute_rec(weaker, 9.0, 9.0, collisions=100_000)
    records[point_key(failed)] = {"status": "failed", "failure": "stall", "gamma_T": None}
    st = study(list(wanted) + [outside, small_vc, weaker, failed], atlas)
    res = atlas_check.analyse(st, lambda p: records.get(point_key(p))).summary["atlas_check"]
    assert res["status"] == "checked"
    dil = res["dilute"]
    got = {(r["scene"]["restitution"], r["scene"]["mass_ratio"], r["scene"]["inertia"]): r for r in dil["rows"]}
    assert len(got) == 4
    for p, (zT, zR) in wanted.items():
        row = got[(p.scene.restitution, p.scene.mass_ratio, p.scene.inertia)]
        g = _theory(p.scene)
        for q, z in (("gamma_T", zT), ("gamma_R", zR)):
            assert row[q]["z"] == pytest.approx(z, abs=1e-9)
            assert row[q]["atlas"] == pytest.approx(g[q], rel=1e-9)
            assert row[q]["atlas_err"] == pytest.approx(ATLAS_REL * g[q], rel=1e-9)
            assert row[q]["budget"]["density"] == 0.0
    cov = dil["coverage"]
    assert cov["count"] == 8 and cov["scenes"] == 4
    assert (cov["within_1"], cov["within_2"], cov["within_3"]) == (0.5, 0.75, 0.875)
    assert cov["max_abs_z"] == pytest.approx(3.5)
    assert cov["by_gamma"]["gamma_T"]["within_1"] == 0.5 and cov["by_gamma"]["gamma_T"]["within_3"] == 0.75
    assert cov["by_gamma"]["gamma_R"]["within_1"] == 0.5 and cov["by_gamma"]["gamma_R"]["within_2"] == 1.0
    assert [s["scene"]["inertia"] for s in dil["skipped"]] == [pytest.approx(1 / 48)]
    assert "outside the atlas range" in dil["skipped"][0]["reason"]
    assert res["density"]["rows"] == [] and res["density"]["coverage"]["count"] == 0
    assert res["atlas"]["seed"] == 7 and res["atlas"]["version"] == "stand-in" and res["atlas"]["sha256"] is None
    assert res["atlas"]["interpolation"] == {"gamma_T": INTERP, "gamma_R": INTERP}
    assert "(4 scenes): 50 % within 1, 75 % within 2, 88 % within 3 (8 z, the largest 3.50)" in res["line"]


def test_the_md_table_adds_the_density_law_and_its_error(atlas):
    # the law is relative: gamma = limit (1 + r n), its error err_r n limit (the stand-in limit: the theory)
    law = DensityLaw.load().slopes(0.5, 1.0, 1 / 12)
    r = {"gamma_T": float(law.gamma_T), "gamma_R": float(law.gamma_R)}
    e = {"gamma_T": float(law.gamma_T_err), "gamma_R": float(law.gamma_R_err)}
    n = 0.1
    p = md(0.5, n)
    g = _theory(p.scene)
    value = {q: g[q] * (1 + r[q] * n) for q in g}
    sigma = {q: g[q] * math.sqrt(NODE ** 2 + INTERP ** 2 + (e[q] * n) ** 2) for q in g}
    run_err = {q: 0.004 for q in g}
    run = {"gamma_T": value["gamma_T"] - 0.01, "gamma_R": value["gamma_R"] + 0.002}
    unknown = md(0.5, n, m=0.01)              # no density law outside its grid (m/M 0.1 to 10)
    dense = md(0.5, 1.0)                      # beyond n L^2 = 0.3: not a candidate at all
    overlap = md(0.5, n, returns=False)       # the overlap-only MD: another rung
    records = {point_key(p): rec(run, run_err, 100_000),
               point_key(unknown): rec(g, run_err, 100_000), point_key(dense): rec(g, run_err, 100_000),
               point_key(overlap): rec(g, run_err, 100_000)}
    res = atlas_check.analyse(study([p, unknown, dense, overlap], atlas),
                              lambda x: records.get(point_key(x))).summary["atlas_check"]
    (row,) = res["density"]["rows"]
    assert row["scene"]["density"] == n
    for q in g:
        assert row[q]["atlas"] == pytest.approx(value[q], rel=1e-12)
        assert row[q]["atlas_err"] == pytest.approx(sigma[q], rel=1e-9)
        assert row[q]["z"] == pytest.approx((value[q] - run[q]) / math.hypot(sigma[q], run_err[q]), rel=1e-9)
        assert row[q]["density_correction"] == pytest.approx(r[q] * n * g[q], rel=1e-12)
    assert [s["scene"]["mass_ratio"] for s in res["density"]["skipped"]] == [0.01]
    assert "not known" in res["density"]["skipped"][0]["reason"]


def test_atlas_answer_is_what_predict_answers_from_the_atlas(atlas):
    scene = Scene(density=0.02, **KNOWN)
    pr = predict(scene, 0.01, max_cpu=0, atlas=atlas)
    ans = atlas_answer(scene, atlas=atlas)
    assert pr.source == "atlas"
    for q in ("gamma_T", "gamma_R"):
        assert getattr(ans, q) == getattr(pr, q)
    assert ans.error_budget == pr.error_budget and ans.density_correction == pr.density_correction
    assert 0 < ans.min_tolerance <= 0.01
    with pytest.raises(Exception, match="cannot answer"):  # just under the least tolerance: predict refuses
        predict(scene, ans.min_tolerance * 0.999, max_cpu=0, atlas=atlas)
    # the dilute limit: the limit itself, at a needle without a density law too
    dil = atlas_answer(Scene(0.3, density=5.0), atlas=atlas, dilute=True)
    g = _theory(Scene(0.3))
    assert dil.gamma_T.value == pytest.approx(g["gamma_T"], rel=1e-9)
    assert dil.gamma_R.error == pytest.approx(ATLAS_REL * g["gamma_R"], rel=1e-9)
    assert dil.density_correction == {"gamma_T": 0.0, "gamma_R": 0.0}


# --- without an atlas ---------------------------------------------------------------------------

def test_no_atlas_is_one_line_and_recorded(monkeypatch):
    p = enc(0.5)
    records = {point_key(p): dilute_rec(p, 0.0, 0.0)}
    monkeypatch.setattr(atlas_check, "default_atlas", lambda: None)   # the package ships none
    for spec in (None, False):
        a = atlas_check.analyse(study([p], spec), lambda x: records.get(point_key(x)))
        res = a.summary["atlas_check"]
        assert res["status"] == "no atlas" and res["atlas"] is None and "dilute" not in res
        assert a.headline is None
        text = atlas_check.render(study([p], spec), a).text
        assert len(text) == 1 and "nothing was checked" in text[0]
    assert "no atlas ships" in atlas_check.analyse(study([p], None), records.get).summary["atlas_check"]["line"]


def test_an_atlas_without_held_out_scenes_or_unreadable_is_said_not_checked(tmp_path):
    p = enc(0.5)
    raw = stand_in_atlas(held_out=False)
    res = atlas_check.analyse(study([p], raw), lambda x: None).summary["atlas_check"]
    assert res["status"] == "not usable" and "no measured interpolation error" in res["line"]
    bad = tmp_path / "atlas.json"
    bad.write_text("{not json")
    res = atlas_check.analyse(study([p], str(bad)), lambda x: None).summary["atlas_check"]
    assert res["status"] == "unreadable" and "is not JSON" in res["line"]
    bad.write_text(json.dumps({"format": "needlebath-atlas", "format_version": 1}))  # no nodes
    res = atlas_check.analyse(study([p], bad), lambda x: None).summary["atlas_check"]
    assert res["status"] == "unreadable" and "could not be read" in res["line"]


def test_an_atlas_file_is_named_by_its_hash(tmp_path, atlas):
    import hashlib
    path = tmp_path / "atlas.json"
    path.write_text(json.dumps(atlas.to_dict()))
    p = enc(0.5)
    records = {point_key(p): dilute_rec(p, 1.0, -1.0)}
    res = atlas_check.analyse(study([p], path), lambda x: records.get(point_key(x))).summary["atlas_check"]
    assert res["atlas"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert res["atlas"]["source"] == "file" and res["dilute"]["rows"][0]["gamma_T"]["z"] == pytest.approx(1.0)


# --- the report ---------------------------------------------------------------------------------

def test_the_study_reuses_the_reports_points_and_runs_nothing_new():
    for b in (budget.QUICK, budget.FULL):
        (st,) = atlas_check.studies(b)
        others = {point_key(p) for module, s in ((m, s) for m in atlas_check.registry() if m is not atlas_check
                                                 for s in m.studies(b)) for p in s.points}
        keys = [point_key(p) for p in st.points]
        assert keys and set(keys) <= others and len(keys) == len(set(keys))
        kinds = {atlas_check._kind(p) for p in st.points}
        assert kinds == {"dilute", "density"}
        assert all(p.scene.density <= 0.3 for p in st.points if p.method == "md")
        assert not any("collapse_speed" in p.opts or "arrivals" in p.opts for p in st.points)


def test_the_study_is_in_the_report_and_in_results(tmp_path, atlas):
    p, q = enc(0.5), md(0.5, 0.1)
    records = {point_key(p): dilute_rec(p, 0.5, -1.5),
               point_key(q): rec(_theory(q.scene), {"gamma_T": 0.004, "gamma_R": 0.004}, 100_000)}
    summary = analyse([(atlas_check, study([p, q], atlas))], records, budget=budget.QUICK, seed=0, missing=[],
                      out_dir=tmp_path)
    res = json.loads(json.dumps(summary))
    assert res["atlas_check"]["status"] == "checked"
    assert res["atlas_check"]["dilute"]["coverage"]["count"] == 2
    assert res["atlas_check"]["density"]["coverage"]["count"] == 2
    md_text = (tmp_path / "report.md").read_text()
    assert f"## {atlas_check.TITLE}" in md_text
    assert "Atlas check, the given atlas (needlebath stand-in, seed 7)" in md_text
    assert md_text.count("Atlas check, the given atlas") == 2          # in its section and in the verdict
    assert "| alpha=0.5, m/M=1, I=1/12 | γT |" in md_text and "| +0.50 |" in md_text and "| -1.50 |" in md_text
    assert "| alpha=0.5, m/M=1, I=1/12, nL²=0.1 | γR |" in md_text
    assert 'id="atlas_check"' in (tmp_path / "report.html").read_text()
