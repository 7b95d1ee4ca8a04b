"""Report writer smoke test: the whole validate pipeline on stand-in methods.

The real methods are replaced (for this test only) by tiny closed-form stand-ins with
replica noise, so the test checks the machinery - studies, verdicts, charts, the
self-contained HTML, the Markdown twin, results.json - not the physics.
"""

from __future__ import annotations

import base64
import json
import math
import re

import pytest

from helpers import TINY, fake_dsmc, fake_md
from needlebath.validation import points as runner
from needlebath.validation.points import rung as rung_of
from needlebath.validation.ladder import K_AGREE, VERDICT_TITLES, verdict
from needlebath.validation.report import Figure, Section, Table, write_report
from needlebath.validation.suite import run_validation, verdict_sections


def test_verdict_states_k_and_the_difference():
    t = {"gamma_T": 0.75, "gamma_T_err": 0.0, "gamma_R": 0.70, "gamma_R_err": 0.0, "status": "ok"}
    d = {"gamma_T": 0.751, "gamma_T_err": 0.001, "gamma_R": 0.70, "gamma_R_err": 0.001, "status": "ok"}
    text, worst = verdict({"theory": t, "dsmc": d})
    assert text.startswith(f"agree (k={K_AGREE:g}") and worst == pytest.approx(1.0)
    d2 = dict(d, gamma_R=0.71)                      # 10 error bars off
    text, worst = verdict({"theory": t, "dsmc": d2, "md": None})
    assert text.startswith("differ") and "+1.43%" in text and "+10.0σ" in text and "md missing" in text


def test_report_shows_figures_then_tables_folded_in_html_and_whole_in_markdown(tmp_path):
    png = b"\x89PNG\r\n\x1a\n" + b"0" * 16
    rows = [[f"scene {i}", f"cell {i}"] for i in range(30)]
    sections = [Section("Top", text=["words"], tables=[Table(["a", "b"], [["1", "2"]], "plain")]),
                Section("Sub", anchor="sub", level=3, figures=[Figure("sub.png", png, "the picture")],
                        tables=[Table(["scene", "cell"], rows, "every scene", folded=True)])]
    write_report(tmp_path, "title", ["intro"], sections)
    html = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    sub = html[html.index('<h3 id="sub">'):]
    assert sub.index('<a href="sub.png"><img') < sub.index("<details><summary>every scene</summary>")
    folded = sub[sub.index("<details>"):sub.index("</details>")]
    assert folded.count("<tr>") == 31 and "scene 29" in folded        # header and all 30 rows, inside
    assert html.count("<details>") == 1                                 # the plain table is not folded
    assert '<a href="#sub">' not in html                                # a subsection is not in the contents
    assert "<details>" not in md and "### Sub" in md
    assert md.index("![the picture](sub.png)") < md.index("*every scene*")
    assert all(f"| scene {i} | cell {i} |" in md for i in range(30))


def test_verdict_sections_draw_each_study_split_or_not():
    def rec(g):
        return {"status": "ok", "gamma_T": g, "gamma_T_err": 0.001, "gamma_R": g, "gamma_R_err": 0.001}
    split = {p: {q: {"value": 0.01, "err": 0.001} for q in ("gamma_T", "gamma_R")}
             for p in ("bath", "overlap", "correlation")}
    recs = {"theory": rec(0.5), "dsmc": rec(0.5), "encounter": rec(0.51), "md": rec(0.53)}
    rows = [{"study": "plain", "scene": {"restitution": 0.5}, "recs": recs, "cells": ["a"] + ["-"] * 12},
            {"study": "dense", "scene": {"restitution": 0.5}, "recs": recs, "cells": ["b"] + ["-"] * 12,
             "split": split}]
    notes = []
    secs = verdict_sections(rows, {"plain": "Plain study", "dense": "Density study"}, notes)
    assert not notes and [s.title for s in secs] == ["Verdict: Plain study", "Verdict: Density study"]
    for s, split_ in zip(secs, (False, True)):
        (fig,) = s.figures
        (table,) = s.tables
        assert fig.png[:4] == b"\x89PNG" and table.folded and table.header == VERDICT_TITLES
        assert ("split into bath, overlap, correlation" in fig.caption) is split_


def test_validate_pipeline_on_stand_ins(fakes, tmp_path, monkeypatch):
    import needlebath.validation.executors
    computed = []                                     # every point computation, counted
    real_run_point = needlebath.validation.executors.run_point
    monkeypatch.setattr(needlebath.validation.executors, "run_point",
                        lambda p, *a, **k: computed.append(p) or real_run_point(p, *a, **k))
    summary = run_validation(TINY, tmp_path, seed=3, workers=1, leave_out=[("md", "relax")])
    assert len(computed) == summary["timing"]["points"] > 0
    assert not (tmp_path / "points.jsonl.lock").exists()   # the writer's lock file goes with it
    html = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    # self-contained: embedded PNGs, no external resources
    assert "data:image/png;base64," in html
    assert not re.search(r'(src|href)="(http|//)', html) and "<script" not in html
    pngs = re.findall(r'data:image/png;base64,([A-Za-z0-9+/=]+)', html)
    assert all(base64.b64decode(p)[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    for name in ("fig2.png", "fig3.png", "fig4.png", "fig5.png", "fig6.png", "density_breakdown.png",
                 "relaxation.png", "frozen_rate.png", "work_precision.png", "map_md_density.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG", name
        assert f"({name})" in md
    assert len(pngs) == md.count("![")                 # the same figures in both
    # the verdict opens with one figure per study, each followed by its table: folded in the HTML, whole in the md
    verdict_studies = list(dict.fromkeys(v["study"] for v in json.loads((tmp_path / "results.json").read_text())["verdict"]))
    assert "fig2" in verdict_studies and "density" in verdict_studies
    for study in verdict_studies:
        assert (tmp_path / f"verdict_{study}.png").read_bytes()[:4] == b"\x89PNG", study
        part = html[html.index(f'<h3 id="verdict-{study}">'):]
        part = part[:part.index("<h", 4)]
        assert part.index(f'<a href="verdict_{study}.png"><img') < part.index("<details><summary>") < part.index("<table>")
    assert html.index('<h3 id="verdict-') < html.index('<h2 id="fig2">')
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["k"] == K_AGREE and res["verdict"] and res["work_precision"]
    # the stand-in MD drifts by 0.02 n; at n = 1 with 1000 collisions (err ~0.016) ... and stalls at alpha=0
    cats = res["studies"]["map_md_density"]["categories"]
    assert cats[0] == ["stall", "stall"]
    # the md relaxation is left out: the report says so instead of inventing it
    assert any(m["method"] == "md" and m["task"] == "relax" for m in res["missing"])
    assert "Missing: md (relax)" in md
    for v in res["verdict"]:
        assert v["verdict"].split(" ")[0] in ("agree", "differ:", "no")
        assert f"| {v['scene']} | {v['theory γT']} |" in md                # every scene's row, whole, in report.md
    pt = res["studies"]["fig2"]["points"][0]
    for key in ("gamma_T", "gamma_T_err", "scene", "method", "seed", "version", "wall_seconds", "cpu_seconds"):
        assert key in pt
    # the stand-in MD measures no arrivals: no fed point, no split, and the notes say so
    assert res["density_split"] == [] and not any(rung_of(p) == "fed" for p in computed)
    assert any(n.startswith("density split: ") and "no measured arrivals" in n for n in res["notes"])
    assert "Not split (" in md
    # rerun resumes: nothing recomputed (no computation at all), same verdicts
    first = len(computed)
    again = run_validation(TINY, tmp_path, seed=3, workers=1, leave_out=[("md", "relax")])
    assert len(computed) == first
    assert again["verdict"] == res["verdict"]


#: The stand-in MD's measured arrivals: slower fresh points and a few cold returning ones,
#: more of them at higher density.
def _arrivals_of(scene):
    n = scene.density
    return {"arrival_flux": 1.0 - 0.05 * n, "arrival_flux_err": 0.002,
            "arrival_temperature_fresh": 1.0 - 0.02 * n, "arrival_temperature_fresh_err": 0.002,
            "arrival_temperature_returning": 0.8, "arrival_temperature_returning_err": 0.01,
            "returning_fraction": 0.05 * n, "returning_fraction_err": 0.002}


def fake_md_measuring_arrivals(scene, seed, collisions=1000, replicas=4, **kw):
    return dict(fake_md(scene, seed, collisions, replicas, **kw), **_arrivals_of(scene))


def fake_dsmc_fed(scene, seed, collisions=1000, replicas=4, rate="exact", operator="contact", arrivals=None, **kw):
    """The stand-in encounter limit, scaled by the fed arrivals' mean temperature."""
    rec = fake_dsmc(scene, seed, collisions, replicas, rate, operator, **kw)
    if arrivals is not None:
        flux, t_f, t_r, f = arrivals
        scale = (1.0 - f) * t_f + f * t_r
        for q in ("gamma_T", "gamma_R"):
            rec[q] *= scale
            rec[q + "_err"] *= scale
        rec["arrivals"] = {"flux": flux, "fresh_temperature": t_f, "returning_temperature": t_r,
                           "returning_fraction": f}
    return rec


def test_density_split_on_stand_ins(fakes, tmp_path, monkeypatch):
    """The density study alone on stand-ins whose MD measures arrivals: a fed point per MD point
    (a second phase, resumed like the first), results.json's density_split with bath +
    remainder = total within 2 combined error bars, the study's rows split in the verdict
    figure, and the report naming the part that carries each gap."""
    import needlebath.validation.executors
    import needlebath.validation.suite as suite
    from needlebath.validation.studies import all_studies

    runner.register_method("md", fake_md_measuring_arrivals)
    runner.register_method("dsmc", fake_dsmc_fed)
    monkeypatch.setattr(suite, "all_studies", lambda b: [(m, st) for m, st in all_studies(b) if st.name == "density"])
    computed = []
    real_run_point = needlebath.validation.executors.run_point
    monkeypatch.setattr(needlebath.validation.executors, "run_point",
                        lambda p, *a, **k: computed.append(p) or real_run_point(p, *a, **k))
    res = run_validation(TINY, tmp_path, seed=3, workers=1)
    mds = [p for p in computed if rung_of(p) == "md" and p.scene.restitution > 0]
    feds = [p for p in computed if rung_of(p) == "fed"]
    overlaps = [p for p in computed if rung_of(p) == "overlap" and p.scene.restitution > 0]
    assert len(feds) == len(mds) == len(overlaps) > 0 and res["timing"]["points"] == len(computed)
    split = res["density_split"]
    assert sorted((s["scene"]["restitution"], s["scene"]["mass_ratio"], s["scene"]["density"]) for s in split) == \
        sorted((p.scene.restitution, p.scene.mass_ratio, p.scene.density) for p in mds)
    for s in split:
        assert s["arrivals"]["returning_fraction"] == pytest.approx(0.05 * s["scene"]["density"])
        for q in ("gamma_T", "gamma_R"):
            t, b, r = s["total"][q], s["bath"][q], s["remainder"][q]
            assert abs(b["value"] + r["value"] - t["value"]) <= 2 * math.hypot(t["err"], b["err"], r["err"])
            assert b["err"] > s["fed"][q]["err"] > 0 and s["fed_input_err"][q] > 0  # the inputs' error enters
            parts = sum(s[p][q]["value"] for p in ("bath", "overlap", "correlation"))
            assert parts == pytest.approx(t["value"], abs=1e-12)
            assert s["carrier"][q] in ("bath", "overlap", "correlation", "neither resolved")
        assert set(s["fed_arrivals"]) == {k + e for k in s["arrivals"] for e in ("", "_err")}
    rows = [v for v in res["verdict"] if v["study"] == "density"]
    assert len(rows) == len(mds) + sum(1 for p in computed if rung_of(p) == "md" and p.scene.restitution == 0)
    html = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    assert "split into bath, overlap, correlation" in html and "the part carrying MD − encounter (the larger one resolved at k = 3): γT " in md
    assert not res["notes"]
    # a rerun resumes both phases: nothing is computed again
    first = len(computed)
    again = run_validation(TINY, tmp_path, seed=3, workers=1)
    assert len(computed) == first and again["density_split"] == split


def test_validate_cli_bad_input_is_one_line(tmp_path, capsys):
    from needlebath.cli import main
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["validate", "--quick", "--out", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a directory" in err[0]
    with pytest.raises(SystemExit) as exc:
        main(["validate", "--quick", "--full", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
