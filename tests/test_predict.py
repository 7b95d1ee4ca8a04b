"""predict: the choice of source, the error budget, plans, refusals, the command line and its
JSON, and the same answer whatever the workers.

The choice is checked with a stand-in atlas (the theory at the nodes, relative error bars 1e-3,
a stated interpolation error) and stand-in runs (``fake_encounter``, ``fake_md``: the theory
with relative noise 2 / sqrt(N), the MD with a known density slope), so that no real run is
needed but for the one test of workers, a tiny real encounter DSMC.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from needlebath import Scene, theory
from needlebath.cli import main
from needlebath.result import Cost, Estimate, Provenance, record
from needlebath.scene import InputError
from needlebath.validation import atlas as A
from needlebath.validation import points as runner
from needlebath.validation import predict as P

#: The needle of the density law best measured: alpha = 0.5, M = m, I = 1/12 (README, "Known
#: limitations": gamma_R slope -0.0378(18) per unit n L^2).
KNOWN = dict(restitution=0.5, mass_ratio=1.0, inertia=1.0 / 12.0)
CALLS: list = []
MD_SLOPE = 0.05  # the stand-in MD's relative slope per unit n L^2


def _noisy(scene, seed, collisions, factor):
    th = theory.solve(Scene(scene.restitution, mass_ratio=scene.mass_ratio, inertia=scene.inertia))
    rel = 2.0 / math.sqrt(collisions)
    rng = np.random.default_rng(seed)
    T = Estimate(th.gamma_T * factor * (1 + rel * rng.normal()), th.gamma_T * factor * rel)
    R = Estimate(th.gamma_R * factor * (1 + rel * rng.normal()), th.gamma_R * factor * rel)
    return T, R


def fake_encounter(scene, seed, collisions=1000, replicas=4, operator="contact", **_):
    """The stand-in encounter DSMC: the theory, with relative noise 2 / sqrt(N)."""
    CALLS.append(("encounter", scene, collisions))
    assert operator == "encounter" and replicas == P.ENCOUNTER_REPLICAS and scene.density == A.DENSITY
    T, R = _noisy(scene, seed, collisions, 1.0)
    return record(scene, Provenance.of("dsmc", seed, operator="encounter"), T, R,
                  Cost(collisions=collisions, cpu_seconds=collisions * 1e-9))


def fake_md(scene, seed, collisions=1000, replicas=4, **_):
    """The stand-in MD: the theory times (1 + MD_SLOPE n), with relative noise 2 / sqrt(N)."""
    CALLS.append(("md", scene, collisions))
    assert replicas == P.MD_REPLICAS
    T, R = _noisy(scene, seed, collisions, 1.0 + MD_SLOPE * scene.density)
    return record(scene, Provenance.of("md", seed), T, R, Cost(collisions=collisions, cpu_seconds=collisions * 4e-9))


@pytest.fixture
def stand_in():
    saved = dict(runner._ADAPTERS)
    runner.register_method("dsmc", fake_encounter)
    runner.register_method("md", fake_md)
    CALLS.clear()
    yield CALLS
    runner._ADAPTERS.clear()
    runner._ADAPTERS.update(saved)


def stand_in_atlas(interpolation=1e-3, node_error=1e-3) -> A.Atlas:
    """The theory at the atlas nodes, relative error bars ``node_error``, a measured
    interpolation error ``interpolation`` (relative, both gammas)."""
    a, m, i = np.meshgrid(A.ALPHA_AXIS, A.MASS_RATIOS, A.INERTIAS, indexing="ij")
    th = theory.solve_grid(a, m, i)
    gT, gR = th["gamma_T"], th["gamma_R"]
    err = np.where(a < 1, node_error, 0.0)
    held = {"summary": {"count": 32, "gamma_T": {"excess_relative": interpolation},
                        "gamma_R": {"excess_relative": interpolation}}, "scenes": []}
    return A.Atlas(np.array(A.ALPHA_AXIS), np.log10(A.MASS_RATIOS), np.log10(A.INERTIAS), gT, gR, gT * err, gR * err,
                   np.where(a < 1, 1e6, 0), gT, gR, held, {"seed": 0})


@pytest.fixture(scope="module")
def atlas():
    return stand_in_atlas()


# --- the choice ---------------------------------------------------------------------------------

def test_atlas_answers_when_within_tolerance_and_its_budget_adds_up_in_quadrature(atlas, stand_in):
    scene = Scene(density=0.02, **KNOWN)
    pr = P.predict(scene, 0.01, atlas=atlas)
    assert pr.source == "atlas" and not stand_in and pr.cpu_seconds == 0 and pr.collisions == 0
    law = P.DensityLaw.load().slopes(0.5, 1.0, 1 / 12)
    th = theory.solve(scene)
    for q, a, e in (("gamma_T", law.gamma_T, law.gamma_T_err), ("gamma_R", law.gamma_R, law.gamma_R_err)):
        est = getattr(pr, q)
        # the limit (the stand-in atlas: the theory) times 1 + r n, r the law's relative slope
        assert est.value == pytest.approx(getattr(th, q) * (1 + float(a) * 0.02), rel=1e-12)
        parts = [pr.error_budget[p][q] for p in ("interpolation", "statistical", "density")]
        assert parts[0] == pytest.approx(1e-3 * getattr(th, q), rel=1e-9)
        assert parts[2] == pytest.approx(float(e) * 0.02 * getattr(th, q), rel=1e-12)
        assert est.error == pytest.approx(math.sqrt(sum(x * x for x in parts)), rel=1e-12)
        assert est.error <= 0.01 * est.value
    assert pr.within_tolerance and pr.next_tolerance == pytest.approx(0.001)


def test_encounter_run_when_the_atlas_is_too_coarse_or_absent(stand_in):
    scene = Scene(density=0.02, **KNOWN)
    coarse = stand_in_atlas(interpolation=0.02)
    for atlas, why in ((coarse, "total error bar"), (False, "no atlas")):
        stand_in.clear()
        pr = P.predict(scene, 0.01, atlas=atlas, seed=3)
        assert pr.source == "encounter" and stand_in and all(c[0] == "encounter" for c in stand_in)
        assert any(why in r for r in pr.reasons), pr.reasons
        assert pr.error_budget["interpolation"] == {"gamma_T": 0.0, "gamma_R": 0.0}
        assert pr.within_tolerance and pr.collisions == sum(c[2] for c in stand_in)
        # the law's relative slope at this needle, -0.0378 / 0.4445 (density_law.json), times the run's limit
        run = sum(r["gamma_R"] / r["gamma_R_err"] ** 2 for r in pr.runs) / sum(r["gamma_R_err"] ** -2 for r in pr.runs)
        assert pr.density_correction["gamma_R"] == pytest.approx(-0.0378 / 0.4445 * 0.02 * run, rel=0.01)


@pytest.mark.parametrize("scene, why", [
    (Scene(density=0.5, **KNOWN), "beyond 0.3"),
    (Scene(0.05, density=0.02), "not known"),  # outside the law's grid (alpha 0.1-0.9)
    (Scene(0.5, mass_ratio=10.0, inertia=1 / 12, density=0.1), "might reach"),  # a n = +2.2 % of gamma_T
])
def test_md_when_the_density_law_cannot_answer(atlas, stand_in, scene, why):
    pr = P.predict(scene, 0.01, atlas=atlas, seed=1)
    assert pr.source == "md" and {c[0] for c in stand_in} == {"md"}
    assert sum(why in r for r in pr.reasons) == 2, pr.reasons  # the atlas and the encounter run both passed over
    assert pr.density_correction == {"gamma_T": 0.0, "gamma_R": 0.0}
    assert pr.error_budget["density"] == {"gamma_T": 0.0, "gamma_R": 0.0}
    assert pr.gamma_T.value == pytest.approx(theory.solve(scene).gamma_T * (1 + MD_SLOPE * scene.density), rel=0.02)


def test_plan_runs_nothing(stand_in):
    pr = P.predict(Scene(density=0.1, **KNOWN), 0.001, plan=True, atlas=False)
    assert not stand_in and pr.source == "md" and pr.cpu_estimate > 1 and math.isnan(pr.gamma_T.value)
    pl = P.plan(Scene(density=0.1, **KNOWN), "5%", atlas=False)
    assert pl.source == "encounter" and pl.collisions >= P.MIN_COLLISIONS and not stand_in


def test_the_run_is_sized_by_the_work_precision_law(stand_in):
    scene = Scene(density=0.02, **KNOWN)
    c, cpu = P.WorkPrecision.load().at(scene)
    pl = P.plan(scene, 0.002, atlas=False)
    dens = 2 * 0.0018 * 0.02 / theory.solve(scene).gamma_R  # at most this density budget, relative
    assert pl.source == "encounter"
    assert (c / (P.RUN_MARGIN * 0.002)) ** 2 <= pl.collisions <= (c / (P.RUN_MARGIN * math.sqrt(0.002 ** 2 - dens ** 2))) ** 2 * 1.1
    assert pl.cpu_estimate == pytest.approx(pl.collisions * cpu)


def test_refusals(atlas, stand_in):
    with pytest.raises(InputError, match="runs are forbidden"):
        P.predict(Scene(density=0.02, **KNOWN), 0.01, max_cpu=0, atlas=False)
    with pytest.raises(InputError, match="outside the atlas range.*runs are forbidden"):
        P.predict(Scene(0.5, mass_ratio=1000.0, density=0.02), 0.01, max_cpu=0, atlas=atlas)
    with pytest.raises(InputError, match=r"needs about [0-9.e+]+ CPU s"):
        P.predict(Scene(density=0.1, **KNOWN), 0.001, max_cpu=1e-3, atlas=False)
    for bad in (0, -0.01, 1.5, math.nan, "abc", "0%", None):
        with pytest.raises(InputError, match="tolerance"):
            P.predict(Scene(**KNOWN), bad, atlas=False)
    with pytest.raises(InputError, match="max_cpu"):
        P.predict(Scene(**KNOWN), 0.01, max_cpu=-1, atlas=False)
    assert not stand_in


def test_tolerance_as_written():
    assert P.parse_tolerance("1%") == pytest.approx(0.01) and P.parse_tolerance("0.05") == 0.05
    assert P.parse_tolerance(0.001) == 0.001


def test_many_scenes_match_one_by_one(atlas, stand_in):
    scenes = [Scene(a, mass_ratio=m, inertia=1 / 12, density=0.01) for a, m in
              ((0.5, 1.0), (0.51, 1.0), (0.9, 1.0), (0.5, 0.1), (0.5, 10.0))]
    many = P.predict_many(scenes, 0.01, atlas=atlas, max_cpu=0)
    for s, pr in zip(scenes, many):
        one = P.predict(s, 0.01, atlas=atlas, max_cpu=0)
        assert (pr.source, pr.gamma_T, pr.gamma_R) == (one.source, one.gamma_T, one.gamma_R)
    assert not stand_in


# --- the tables ---------------------------------------------------------------------------------

def test_the_shipped_density_law_holds_the_measured_needles():
    law = P.DensityLaw.load()
    s = law.slopes([0.5, 0.5, 0.9, 0.5, 0.5, 0.05], [1.0, 1.03, 1.0, 10.0, 0.1, 1.0], 1 / 12)
    assert s.known.tolist() == [True, True, True, True, True, False]
    # relative slopes: README's -0.0378(18) and +0.0359 per unit n L^2 over the limits 0.4445 and 0.161
    assert s.gamma_R[0] == pytest.approx(-0.0378 / 0.4445, abs=2e-4)
    assert s.gamma_R_err[0] == pytest.approx(0.0018 / 0.4445, abs=2e-4)
    assert s.gamma_T[3] == pytest.approx(0.223, abs=1e-3) and math.isnan(s.gamma_T[5])
    assert law.max_density == P.MAX_DENSITY == 0.3


def test_work_precision_from_records_and_from_an_atlas(atlas):
    recs = [{"scene": {"restitution": 0.5, "mass_ratio": 1.0, "inertia": 0.25}, "gamma_T": 0.5, "gamma_T_err": 0.005,
             "gamma_R": 0.4, "gamma_R_err": 0.002, "collisions": 10**6, "cpu_seconds": 0.8}]
    wp = P.work_precision_from_records(recs)
    c, cpu = wp.at(Scene(0.5, inertia=0.25))
    assert c == pytest.approx(0.01 * 1000 * P.SIZING_SAFETY) and cpu == pytest.approx(8e-7)
    assert wp.at(Scene(0.9, inertia=0.25))[0] == pytest.approx(c * P.OUTSIDE_FACTOR)  # outside its one needle
    assert P.WorkPrecision.from_dict(wp.to_dict()).at(Scene(0.5, inertia=0.25)) == (c, cpu)
    from_atlas = P.WorkPrecision.load().with_atlas(atlas)
    assert from_atlas.at(Scene(**KNOWN))[0] == pytest.approx(1e-3 * 1e3 * P.SIZING_SAFETY)


def test_the_density_law_builder_recovers_a_known_slope(tmp_path, stand_in):
    law = P.build_density_law(tmp_path, [(0.5, 1.0, 1 / 12)], md_collisions=10**7, limit_collisions=10**7,
                              workers=1)
    again = P.DensityLaw.load(tmp_path / "density_law.json")
    th = theory.solve(Scene(**KNOWN))
    s = again.slopes(0.5, 1.0, 1 / 12)
    assert len(law.entries) == 1 and bool(s.known)
    assert abs(float(s.gamma_R) - MD_SLOPE) <= 4 * float(s.gamma_R_err)  # relative, as the stand-in's
    n = len(stand_in)
    P.build_density_law(tmp_path, [(0.5, 1.0, 1 / 12)], md_collisions=10**7, limit_collisions=10**7, workers=1)
    assert len(stand_in) == n  # resumed: nothing recomputed


# --- the command line ---------------------------------------------------------------------------

@pytest.fixture
def atlas_file(tmp_path, atlas):
    path = tmp_path / "atlas.json"
    path.write_text(json.dumps(atlas.to_dict()))
    return str(path)


@pytest.mark.parametrize("argv", [
    ["--tolerance", "0"], ["--tolerance", "abc"], ["--tolerance", "-1%"], ["--tolerance", "nan"],
    ["--max-cpu", "0", "--inertia", "0.5"],  # the density law is not known at I = 0.5: a run is needed
    ["--max-cpu", "0", "--mass-ratio", "1000", "ATLAS"],
    ["--max-cpu", "1e-3", "--tolerance", "0.1%"],
    ["--max-cpu", "-1"], ["--alpha", "2"], ["--mass-ratio", "-1"], ["--atlas", "/nonexistent/atlas.json"],
])
def test_bad_input_is_one_line_and_exit_2(argv, atlas_file, capsys, stand_in):
    argv = [a for a in argv if a != "ATLAS"] + (["--atlas", atlas_file] if "ATLAS" in argv else [])
    try:
        status = main(["predict", "--density", "0.1", *argv])
    except SystemExit as exc:  # argparse's own one-line errors
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "error" in err, err
    if "1e-3" in argv:
        assert "needs about" in err and "CPU s" in err
    assert not stand_in


def test_json_for_one_scene_and_for_a_grid_and_plot_draws_it(atlas_file, capsys, tmp_path, stand_in):
    assert main(["predict", "--alpha", "0.5", "--density", "0.01", "--atlas", atlas_file, "--max-cpu", "0",
                 "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    for k in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "source", "error_budget", "theory_gamma_T",
              "theory_gamma_R", "theory_gamma_R_percent", "cpu_seconds", "collisions", "next_cpu_estimate", "seed",
              "version", "scene", "method"):
        assert k in one, k
    assert one["source"] == "atlas" and set(one["error_budget"]) == {"interpolation", "statistical", "density"}
    assert main(["predict", "--alpha", "0.5", "--mass-ratio", "0.1,1,10", "--density", "0.01", "--atlas",
                 atlas_file, "--max-cpu", "0", "--json"]) == 0
    grid = json.loads(capsys.readouterr().out)
    assert len(grid["points"]) == 3 and {p["source"] for p in grid["points"]} == {"atlas"}
    path = tmp_path / "predict.json"
    path.write_text(json.dumps(grid))
    out = tmp_path / "fig.png"
    assert main(["plot", str(path), "--x", "mass_ratio", "--y", "gamma_T,gamma_R", "--out", str(out)]) == 0
    assert out.stat().st_size > 0 and not stand_in


def test_text_output_names_source_budget_cost_and_theory(atlas_file, capsys, stand_in):
    assert main(["predict", "--density", "0.01", "--atlas", atlas_file, "--max-cpu", "0"]) == 0
    out = capsys.readouterr().out
    for word in ("gamma_T =", "source: atlas", "interpolation", "statistical", "density", "CPU s",
                 "next tighter tolerance", "the paper's equation", "error bars"):
        assert word in out, word


# --- seeds --------------------------------------------------------------------------------------

def test_same_seed_same_answer_with_one_and_two_workers(monkeypatch):
    """A tiny real encounter DSMC, split into two parts (PART_MAX lowered) so that two workers
    really run them apart."""
    monkeypatch.setattr(P.choice, "PART_MAX", 60_000)  # where the runs read it
    scene = Scene(density=0.02, **KNOWN)
    one = P.predict(scene, 0.05, seed=7, workers=1, atlas=False)
    two = P.predict(scene, 0.05, seed=7, workers=2, atlas=False)
    assert one.source == "encounter" and len(one.runs) >= 2
    assert (one.gamma_T, one.gamma_R, one.collisions) == (two.gamma_T, two.gamma_R, two.collisions)
    other = P.predict(scene, 0.05, seed=8, workers=1, atlas=False)
    assert other.gamma_T != one.gamma_T


def _law_entry(alpha, m, r_T, r_R, err=0.01, inertia=1 / 12, limit=0.5):
    """A density-law entry with relative slopes r_T, r_R (absolute = r limit)."""
    return {"alpha": alpha, "mass_ratio": m, "inertia": inertia,
            "half_width": {"alpha": 0.02, "log10_mass_ratio": 0.05, "log10_inertia": 0.05},
            "gamma_T": {"slope": r_T * limit, "slope_err": err * limit, "limit": limit},
            "gamma_R": {"slope": r_R * limit, "slope_err": err * limit, "limit": limit}}


def test_the_density_law_interpolates_inside_its_grid_with_the_spread_as_error():
    corners = [(0.1, 1.0, 0.10, -0.20), (0.9, 1.0, 0.02, 0.00), (0.1, 10.0, 0.30, -0.10), (0.9, 10.0, 0.06, 0.04)]
    law = P.DensityLaw(tuple(_law_entry(*c) for c in corners))
    # the cell's centre (alpha 0.5, m/M = sqrt 10): the mean of the corners; error: 0.01 (+) the spread
    s = law.slopes([0.5, 0.3, 0.5, 0.5, 0.05], [10 ** 0.5, 10 ** 0.75, 10 ** 0.5, 20.0, 3.0],
                   [1 / 12, 1 / 12, 1 / 12 * 10 ** 0.09, 1 / 12, 1 / 12])
    assert s.known.tolist() == [True, True, True, False, False]  # the last two outside the grid
    assert s.gamma_T[0] == pytest.approx(0.12) and s.gamma_R[0] == pytest.approx(-0.065)
    assert s.gamma_T_err[0] == pytest.approx(math.hypot(0.01, 0.28))
    assert s.gamma_R_err[0] == pytest.approx(math.hypot(0.01, 0.24))
    # bilinear: alpha 1/4 of the way, log m/M 3/4 of the way
    want = 0.75 * 0.25 * 0.10 + 0.25 * 0.25 * 0.02 + 0.75 * 0.75 * 0.30 + 0.25 * 0.75 * 0.06
    assert s.gamma_T[1] == pytest.approx(want)
    assert s.gamma_T[2] == s.gamma_T[0]  # within GRID_INERTIA_BAND of the grid's inertia
    far = law.slopes(0.5, 10 ** 0.5, 1 / 12 * 10 ** (P.GRID_INERTIA_BAND + 0.01))
    assert not bool(far.known) and math.isnan(float(far.gamma_T))
    # at a measured needle its own cell answers, not the grid
    at = law.slopes(0.1, 1.0, 1 / 12)
    assert float(at.gamma_T) == pytest.approx(0.10) and float(at.gamma_T_err) == pytest.approx(0.01)


def test_the_density_law_leave_one_out_drops_the_row_of_an_interior_entry():
    rows = [(a, m, r, 0.0) for a, r in ((0.1, 0.0), (0.5, 0.5), (0.9, 0.2)) for m in (1.0, 10.0)]
    law = P.DensityLaw(tuple(_law_entry(*x) for x in rows))
    loo = law.leave_one_out()
    assert [(x["alpha"], x["mass_ratio"]) for x in loo] == [(0.5, 1.0), (0.5, 10.0)]
    t = loo[0]["gamma_T"]
    # from alpha 0.1 and 0.9 (slopes 0 and 0.2): 0.1, error 0.01 (+) 0.2; measured 0.5 +- 0.01
    assert t["predicted"] == pytest.approx(0.1) and t["predicted_err"] == pytest.approx(math.hypot(0.01, 0.2))
    assert t["z"] == pytest.approx((0.1 - 0.5) / math.hypot(math.hypot(0.01, 0.2), 0.01))


def test_the_shipped_density_law_passes_its_own_leave_one_out():
    loo = P.DensityLaw.load().leave_one_out()
    assert len(loo) == 5
    assert all(abs(x[q]["z"]) <= 2 for x in loo for q in ("gamma_T", "gamma_R")), loo


def test_the_dilute_limit_has_no_density_correction_and_no_md(atlas, stand_in):
    far = Scene(0.3, mass_ratio=3.0, inertia=0.2, density=1.0)  # n beyond 0.3 and no law here: unused
    pr = P.predict(far, 0.01, atlas=atlas, dilute=True)
    th = theory.solve(far)
    assert pr.source == "atlas" and pr.dilute and not stand_in
    assert pr.gamma_T.value == pytest.approx(th.gamma_T, rel=1e-12)  # the stand-in atlas is the theory
    assert pr.error_budget["density"] == {"gamma_T": 0.0, "gamma_R": 0.0}
    rec = pr.to_dict()
    assert rec["dilute"] is True and rec["scene"]["density"] == 0.0
    # without an atlas an encounter run answers; the MD never does
    pr = P.predict(far, 0.01, atlas=False, dilute=True, seed=2)
    assert pr.source == "encounter" and {c[0] for c in stand_in} == {"encounter"}
    assert pr.density_correction == {"gamma_T": 0.0, "gamma_R": 0.0}
    tight = P.plan(far, 1e-6, atlas=False, dilute=True)  # 4.5e13 collisions: beyond the encounter run's collision limit
    assert tight.source is None and any("dilute limit" in r for r in tight.reasons), tight.reasons


def test_cli_dilute_refuses_a_density_too(capsys):
    assert main(["predict", "--dilute", "--density", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not both" in err[0]
