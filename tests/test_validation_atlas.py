"""The atlas of the dilute limit: its fixed grid (keys, hence seeds), pooling, top-up sizing,
the ratio interpolation, a resumable build, and bad inputs.

The builds here run a stand-in of the encounter DSMC (``fake_encounter``): the theory times a
known smooth factor, with relative noise c(alpha) / sqrt(collisions) drawn from the point's
seed, so that the passes, the pooling and the interpolation can be checked against a known
answer in a second or two.

Digests are sha256 of the sorted pass-0 point keys (``"\\n"``-joined) and of the held-out
scenes' JSON; a change of a digest changes the seeds of the atlas' points, and the atlas on
disk would no longer be resumed.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math

import numpy as np
import pytest

from needlebath import theory
from needlebath.result import Cost, Estimate, Provenance, record
from needlebath.scene import InputError, Scene
from needlebath.validation import atlas as A
from needlebath.validation import points as runner
from needlebath.validation.points import point_key

PASS0_DIGEST = (468, "fa2523e62d3ec4b13945afa7d10b87d820bda0ea0e879ccf7e7928f60514b866")
# the refinement grid's new nodes (its I midpoints at m/M >= 10^-1/2), added 2026-12-24
REFINED_DIGEST = (234, "a8cfd111f3eb08356eae229a514cbf34f5bc9cc5ea84ec25128e3c2f35abfbe5")
HELD_OUT_DIGEST = "10a87f98822d618d9daf05f3dd6d2a0f458518a82ecff2e670cde74c7fed694c"


# --- the stand-in ------------------------------------------------------------------------------

def factor(alpha, x, y):
    """The known smooth ratio limit / theory of the stand-in (T, R), x = log10 m/M, y = log10 I;
    1 at alpha = 1, as the atlas' exact nodes there require."""
    alpha, x, y = (np.asarray(v, dtype=float) for v in (alpha, x, y))
    f_T = 1 + 0.08 * (1 - alpha) * np.exp(-alpha) * (1 + 0.1 * x + 0.05 * np.sin(x)) * (1 - 0.1 * y)
    f_R = 1 - 0.15 * (1 - alpha) ** 2 * (1 + 0.05 * np.cos(1.3 * x)) * (1 + 0.2 * y ** 2) + 0.02 * np.sin(3 * alpha) * (1 - alpha)
    return f_T, f_R


@functools.lru_cache(maxsize=None)
def _theory(alpha, m, i):
    th = theory.solve_grid(alpha, m, i)
    return float(th["gamma_T"]), float(th["gamma_R"])


def noise_scale(alpha):
    """Relative error of a stand-in point at N collisions is noise_scale(alpha) / sqrt(N): above
    TARGET at 1e6 collisions for alpha < 0.6, below it above."""
    return 0.4 + 1.6 * (1 - alpha)


CALLS: list = []
STOP_AFTER: list = []  # when set: raise KeyboardInterrupt at that call


def fake_encounter(scene, seed, collisions=1000, replicas=4, operator="contact", **_):
    """The stand-in encounter DSMC (registered as method ``dsmc`` for a test)."""
    CALLS.append((scene, collisions, seed))
    if STOP_AFTER and len(CALLS) >= STOP_AFTER[0]:
        STOP_AFTER.clear()
        raise KeyboardInterrupt
    assert operator == "encounter" and replicas == A.REPLICAS and scene.density == A.DENSITY
    f_T, f_R = factor(scene.restitution, math.log10(scene.mass_ratio), math.log10(scene.inertia))
    th_T, th_R = _theory(scene.restitution, scene.mass_ratio, scene.inertia)
    rel = noise_scale(scene.restitution) / math.sqrt(collisions)
    rng = np.random.default_rng(seed)
    gT, gR = th_T * float(f_T), th_R * float(f_R)
    T = Estimate(gT * (1 + rel * rng.normal()), gT * rel)
    R = Estimate(gR * (1 + rel * rng.normal()), gR * rel)
    return record(scene, Provenance.of("dsmc", seed, operator="encounter", collapse="slide", snap_speed=0.001), T, R,
                  Cost(collisions=collisions, wall_seconds=collisions * 1e-9, cpu_seconds=collisions * 1e-9))


@pytest.fixture
def stand_in():
    """The encounter DSMC replaced by :func:`fake_encounter` for one test."""
    saved = dict(runner._ADAPTERS)
    runner.register_method("dsmc", fake_encounter)
    CALLS.clear()
    STOP_AFTER.clear()
    yield CALLS
    runner._ADAPTERS.clear()
    runner._ADAPTERS.update(saved)
    STOP_AFTER.clear()


def exact_pooled(rel=1e-4):
    """Node scene -> Pooled of the stand-in's noiseless values."""
    out = {}
    for s in A.node_scenes():
        f_T, f_R = factor(s.restitution, math.log10(s.mass_ratio), math.log10(s.inertia))
        th_T, th_R = _theory(s.restitution, s.mass_ratio, s.inertia)
        gT, gR = th_T * float(f_T), th_R * float(f_R)
        out[s] = A.Pooled(Estimate(gT, rel * gT), Estimate(gR, rel * gR), 10**7, 1, 1.0)
    return out


# --- the grid ----------------------------------------------------------------------------------

def _digest(keys):
    keys = sorted(set(keys))
    return len(keys), hashlib.sha256("\n".join(keys).encode()).hexdigest()


def test_the_grid_is_the_one_fixed_and_its_keys_are_stable():
    assert A.ALPHAS == (0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)
    assert A.ALPHA_AXIS[-1] == 1.0 and len(A.ALPHA_AXIS) == 14
    assert np.array_equal(A.MASS_RATIOS, np.geomspace(0.01, 100, 9))
    assert np.array_equal(A.INERTIAS, np.geomspace(1 / 16, 1, 4))
    assert A.REFINED_MASS_RATIOS == A.MASS_RATIOS[3:] and A.REFINED_INERTIAS[::2] == A.INERTIAS
    pts = A.pass0_points()
    assert all(p.method == "dsmc" and p.opts == {"collisions": 10**6, "replicas": 16, "repeat": 0,
                                                  "operator": "encounter"} and p.scene.density == 1.0 for p in pts)
    base = len(A.ALPHAS) * len(A.MASS_RATIOS) * len(A.INERTIAS)
    assert _digest(point_key(p) for p in pts[:base]) == PASS0_DIGEST  # the base grid's keys are those computed
    assert _digest(point_key(p) for p in pts[base:]) == REFINED_DIGEST
    held = [json.dumps(s.to_dict(), sort_keys=True) for s in A.HELD_OUT]
    assert len(A.HELD_OUT) == A.HELD_OUT_COUNT >= 30 and len(set(held)) == len(held)
    assert hashlib.sha256("\n".join(held).encode()).hexdigest() == HELD_OUT_DIGEST
    assert A.held_out_scenes() == A.HELD_OUT  # the stated seed gives them again
    for s in A.HELD_OUT:  # inside the range, off the nodes
        assert 0 <= s.restitution < 1 and 0.01 <= s.mass_ratio <= 100 and 1 / 16 <= s.inertia <= 1
        assert (s.restitution, s.mass_ratio, s.inertia) not in {(n.restitution, n.mass_ratio, n.inertia)
                                                                 for n in A.node_scenes()}


def test_nearest_node_is_nearest_on_each_axis_in_the_atlas_coordinates():
    s = Scene(0.99, mass_ratio=0.012, inertia=0.9)
    assert A.nearest_node(s) == Scene(0.95, mass_ratio=0.01, inertia=1.0)  # alpha = 1 is not computed
    s = Scene(0.06, mass_ratio=0.055, inertia=0.25)  # log10 0.055 = -1.26: nearer -1.5 than -1
    assert A.nearest_node(s) == Scene(0.05, mass_ratio=A.MASS_RATIOS[1], inertia=A.INERTIAS[2])


# --- pooling and sizing ------------------------------------------------------------------------

def test_pooling_is_by_inverse_variance_and_skips_failed_points():
    recs = [{"status": "ok", "gamma_T": 1.0, "gamma_T_err": 0.1, "gamma_R": 2.0, "gamma_R_err": 0.2,
             "collisions": 100, "cpu_seconds": 1.0},
            {"status": "ok", "gamma_T": 1.3, "gamma_T_err": 0.2, "gamma_R": 2.6, "gamma_R_err": 0.1,
             "collisions": 400, "cpu_seconds": 3.0},
            {"status": "failed", "gamma_T": None, "gamma_T_err": None, "gamma_R": None, "gamma_R_err": None,
             "collisions": 50, "cpu_seconds": 9.0}]
    p = A.pool(recs)
    # weights 100 and 25 (gamma_T), 25 and 100 (gamma_R)
    assert p.gamma_T.value == pytest.approx((100 * 1.0 + 25 * 1.3) / 125)
    assert p.gamma_T.error == pytest.approx(1 / math.sqrt(125))
    assert p.gamma_R.value == pytest.approx((25 * 2.0 + 100 * 2.6) / 125)
    assert p.gamma_R.error == pytest.approx(1 / math.sqrt(125))
    assert (p.collisions, p.points, p.cpu_seconds) == (500, 2, 4.0)
    assert A.relative_error(p) == pytest.approx(max(p.gamma_T.error / p.gamma_T.value,
                                                    p.gamma_R.error / p.gamma_R.value))
    assert A.pool(recs[2:]) is None


def test_topup_is_sized_by_the_inverse_square_root_law_within_its_bounds():
    assert A.topup_collisions(A.TARGET, 10**6) == 0  # at the target: nothing
    # 0.3 % at 1e6: 1e6 ((0.003/0.0009)^2 - 1) = 10.11e6, rounded up to two figures
    assert A.topup_collisions(3e-3, 10**6) == 11_000_000
    assert A.topup_collisions(1.05e-3, 10**6) == A.MIN_TOPUP  # 361 000 would be too few
    assert A.topup_collisions(0.05, 10**6) == A.POINT_MAX
    # with the stand-in's exact N^-1/2 law, one top-up brings a node to REACH or below
    for alpha in (0.0, 0.3, 0.5):
        c, n0 = noise_scale(alpha), A.PASS0_COLLISIONS
        n1 = A.topup_collisions(c / math.sqrt(n0), n0)
        assert A.TARGET * 0.8 < c / math.sqrt(n0 + n1) <= A.REACH


def test_held_out_points_are_four_times_the_node_in_parts_of_at_most_the_point_maximum():
    s = A.HELD_OUT[0]
    (p,) = A.held_out_points(s, 12_000_000)
    assert p.opts["collisions"] == 48_000_000 and p.opts["repeat"] == 0 and p.scene == s
    parts = A.held_out_points(s, 3 * 10**8)
    assert len(parts) == 6 and {q.opts["collisions"] for q in parts} == {A.POINT_MAX}
    assert sorted(q.opts["repeat"] for q in parts) == list(range(6))


# --- the interpolation -------------------------------------------------------------------------

def test_interpolation_returns_the_node_values_at_the_nodes():
    atlas = A.Atlas.from_dict(A.assemble(exact_pooled()))
    assert atlas.method == "cubic"
    a, m, i = np.meshgrid(A.ALPHA_AXIS, A.MASS_RATIOS, A.INERTIAS, indexing="ij")
    got = atlas.interpolate(a, m, i)
    assert np.array_equal(got.gamma_T, atlas.gamma_T) and np.array_equal(got.gamma_R, atlas.gamma_R)
    assert np.array_equal(got.gamma_T_err, atlas.gamma_T_err) and np.array_equal(got.gamma_R_err, atlas.gamma_R_err)
    assert np.all(got.gamma_T[-1] == 1.0) and np.all(got.gamma_R_err[-1] == 0.0)  # alpha = 1: equipartition
    # the spline itself passes through the nodes (a direct solve, not an iterative one), so a query
    # just off a node is continuous with it
    off = atlas.interpolate(a[:-1] + 1e-9, m[:-1], i[:-1])
    assert np.allclose(off.gamma_T, atlas.gamma_T[:-1], rtol=1e-7, atol=0)
    assert np.allclose(off.gamma_R, atlas.gamma_R[:-1], rtol=1e-7, atol=0)
    one = atlas.interpolate(0.5, 1.0, A.INERTIAS[1])
    assert one.gamma_T.shape == () and float(one.gamma_T) == atlas.gamma_T[7, 4, 1]


def test_the_refinement_is_exact_at_its_nodes_and_continuous_at_its_seams():
    atlas = A.Atlas.from_dict(A.assemble(exact_pooled()))
    r = atlas.refinement
    assert r is not None and r.gamma_T.shape == (14, len(A.REFINED_MASS_RATIOS), len(A.REFINED_INERTIAS))
    a, m, i = np.meshgrid(A.ALPHA_AXIS, A.REFINED_MASS_RATIOS, A.REFINED_INERTIAS, indexing="ij")
    got = atlas.interpolate(a, m, i)
    assert np.array_equal(got.gamma_T, r.gamma_T) and np.array_equal(got.gamma_R, r.gamma_R)
    assert np.array_equal(got.gamma_R_err, r.gamma_R_err)
    # the base grid's nodes inside the refinement are the refinement's nodes, the same values
    assert np.array_equal(r.gamma_R[:, :, ::2], atlas.gamma_R[:, 3:, :])
    # continuous where the refinement takes over (x0) and where its taper ends (x0 - TAPER)
    rng = np.random.default_rng(3)
    alpha, y = rng.random(200), math.log10(1 / 16) * rng.random(200)
    x0 = r.log10_mass_ratio[0]
    for x in (x0, x0 - A.TAPER):
        lo, hi = atlas.interpolate(alpha, 10 ** (x - 1e-9), 10 ** y), atlas.interpolate(alpha, 10 ** (x + 1e-9), 10 ** y)
        assert np.allclose(lo.gamma_R, hi.gamma_R, rtol=1e-7, atol=0) and np.allclose(lo.gamma_T, hi.gamma_T, rtol=1e-7)
    # below the taper the refinement plays no part: the base atlas alone
    base = A.Atlas(*(getattr(atlas, f) for f in ("alpha", "log10_mass_ratio", "log10_inertia", "gamma_T", "gamma_R",
                                                 "gamma_T_err", "gamma_R_err", "collisions", "theory_gamma_T",
                                                 "theory_gamma_R")))
    x = x0 - A.TAPER - 0.01 - rng.random(200) * (x0 - A.TAPER + 2 - 0.01)
    assert np.array_equal(atlas.interpolate(alpha, 10 ** x, 10 ** y).gamma_R, base.interpolate(alpha, 10 ** x, 10 ** y).gamma_R)


def test_the_refinement_resolves_what_the_base_grid_misses_along_inertia():
    # a factor that bends along log I at the light needles only (as the encounter limit does)
    def bent(alpha, x, y):
        f_T, f_R = factor(alpha, x, y)
        light = 1 / (1 + np.exp(-4 * (np.asarray(x) - 0.5)))
        return f_T, f_R * (1 + 0.04 * (1 - np.asarray(alpha)) * light * np.sin(6 * np.asarray(y)))
    pooled = {}
    for s in A.node_scenes():
        f_T, f_R = bent(s.restitution, math.log10(s.mass_ratio), math.log10(s.inertia))
        th_T, th_R = _theory(s.restitution, s.mass_ratio, s.inertia)
        pooled[s] = A.Pooled(Estimate(th_T * float(f_T), 1e-4), Estimate(th_R * float(f_R), 1e-4), 10**7, 1, 1.0)
    atlas = A.Atlas.from_dict(A.assemble(pooled))
    base = A.Atlas(*(getattr(atlas, f) for f in ("alpha", "log10_mass_ratio", "log10_inertia", "gamma_T", "gamma_R",
                                                 "gamma_T_err", "gamma_R_err", "collisions", "theory_gamma_T",
                                                 "theory_gamma_R")))
    rng = np.random.default_rng(11)
    alpha, x, y = 0.95 * rng.random(1000), 2 * rng.random(1000), math.log10(1 / 16) * rng.random(1000)
    th = theory.solve_grid(alpha, 10 ** x, 10 ** y)
    want = th["gamma_R"] * bent(alpha, x, y)[1]
    err_fine = np.abs(atlas.interpolate(alpha, 10 ** x, 10 ** y).gamma_R / want - 1).max()
    err_base = np.abs(base.interpolate(alpha, 10 ** x, 10 ** y).gamma_R / want - 1).max()
    assert err_fine < err_base / 3, (err_fine, err_base)


#: The ratio interpolation's largest error on the stand-in's factor, over these 2000 random
#: scenes, as measured (relative): 6.6e-6 (gamma_T), 1.7e-5 (gamma_R), both at alpha = 0.027, in
#: the first alpha cell (rms 1.2e-6, 2.6e-6); the bound leaves a factor 3.
RATIO_TOLERANCE = 5e-5


def test_ratio_interpolation_recovers_a_smooth_factor_between_the_nodes():
    atlas = A.Atlas.from_dict(A.assemble(exact_pooled()))
    rng = np.random.default_rng(7)
    alpha = rng.random(2000)
    x = -2 + 4 * rng.random(2000)
    y = math.log10(1 / 16) * rng.random(2000)
    got = atlas.interpolate(alpha, 10 ** x, 10 ** y)
    th = theory.solve_grid(alpha, 10 ** x, 10 ** y)
    f_T, f_R = factor(alpha, x, y)
    err_T = np.abs(got.gamma_T / (th["gamma_T"] * f_T) - 1)
    err_R = np.abs(got.gamma_R / (th["gamma_R"] * f_R) - 1)
    assert err_T.max() < RATIO_TOLERANCE and err_R.max() < RATIO_TOLERANCE, (err_T.max(), err_R.max())
    # and the cubic is worth its cost: linear interpolation of the same ratios misses by far more
    lin = A.Atlas(*(getattr(atlas, f) for f in ("alpha", "log10_mass_ratio", "log10_inertia", "gamma_T", "gamma_R",
                                                "gamma_T_err", "gamma_R_err", "collisions", "theory_gamma_T",
                                                "theory_gamma_R")))
    ratios = np.stack([lin.gamma_T / lin.theory_gamma_T, lin.gamma_R / lin.theory_gamma_R], axis=-1)
    object.__setattr__(lin, "_ratio", type(lin._ratio)(lin._ratio.axes, ratios, degree=1))
    lin_R = np.abs(lin.interpolate(alpha, 10 ** x, 10 ** y).gamma_R / (th["gamma_R"] * f_R) - 1)
    assert lin_R.max() > 2 * err_R.max()
    # the node error bars are interpolated relative to the value: 1e-4 inside, 0 only at alpha = 1
    rel = got.gamma_T_err / got.gamma_T
    assert np.all(rel <= 1e-4 * (1 + 1e-12)) and np.all(rel[alpha < 0.95] == pytest.approx(1e-4))


def test_atlas_round_trips_through_its_file(tmp_path):
    rec = A.assemble(exact_pooled(), provenance={"seed": 3})
    path = tmp_path / "atlas.json"
    path.write_text(json.dumps(rec))
    atlas = A.Atlas.load(path)
    assert atlas.provenance == {"seed": 3} and rec["complete"] and rec["shape"] == [14, 9, 4]
    again = A.Atlas.from_dict(json.loads(json.dumps(atlas.to_dict())))
    assert np.array_equal(again.gamma_R, atlas.gamma_R) and np.array_equal(again.theory_gamma_T, atlas.theory_gamma_T)
    assert rec["format_version"] == 2 and np.array_equal(again.refinement.gamma_R, atlas.refinement.gamma_R)
    # a format-1 file (no refinement) is still read
    old = {k: v for k, v in rec.items() if k != "refinement"}
    assert A.Atlas.from_dict(dict(old, format_version=1)).refinement is None
    th = theory.solve_grid(*np.meshgrid(A.ALPHA_AXIS, A.MASS_RATIOS, A.INERTIAS, indexing="ij"))
    assert np.array_equal(atlas.theory_gamma_T, th["gamma_T"])
    cost = A.interpolation_cost(atlas, scenes=1000, repeats=3)
    assert cost["scenes"] == 1000 and cost["many_scenes_cpu_seconds"] >= 0 and cost["one_scene_cpu_seconds"] >= 0


def test_held_out_error_is_in_combined_error_bars_and_relative():
    atlas = A.Atlas.from_dict(A.assemble(exact_pooled()))
    s = A.HELD_OUT[0]
    at = atlas.interpolate(s.restitution, s.mass_ratio, s.inertia)
    meas = A.Pooled(Estimate(float(at.gamma_T) * 1.002, 0.001), Estimate(float(at.gamma_R), 0.001), 4 * 10**7, 1, 1.0)
    out = A.held_out_error(atlas, [(s, meas), (A.HELD_OUT[1], None)])
    (row,) = out["scenes"]
    assert out["summary"]["count"] == 1
    assert row["relative_gamma_T"] == pytest.approx(1 / 1.002 - 1)
    assert row["z_gamma_T"] == pytest.approx((float(at.gamma_T) - meas.gamma_T.value)
                                             / math.hypot(float(at.gamma_T_err), 0.001))
    assert out["summary"]["gamma_R"]["excess_relative"] == 0.0  # no difference at all: none unexplained
    assert out["summary"]["gamma_T"]["excess_relative"] > 0.001


# --- the build ---------------------------------------------------------------------------------

def test_a_resumed_build_computes_nothing_twice(stand_in, tmp_path):
    # interrupted in pass 1
    n0 = len(A.node_scenes())
    STOP_AFTER.append(n0 + 40)
    with pytest.raises(KeyboardInterrupt):
        A.build(tmp_path, seed=5, workers=1, passes=3, held_out=True)
    partial = json.loads((tmp_path / "atlas.json").read_text())  # written from what is finished
    assert partial["complete"] and partial["held_out"] is None
    assert partial["provenance"]["passes"][1]["finished"] == 39
    first = list(CALLS)
    rec = A.build(tmp_path, seed=5, workers=1, passes=3, held_out=True)
    computed = [(c[0], c[1], c[2]) for c in CALLS]
    seeds = [c[2] for c in computed]
    assert len(seeds) == len(set(seeds)) + 1  # only the interrupted point was asked for twice
    assert first[-1][2] in seeds[len(first):]
    again = len(CALLS)
    rec2 = A.build(tmp_path, seed=5, workers=1, passes=3, held_out=True)
    assert len(CALLS) == again and rec2["nodes"] == rec["nodes"] and rec2["held_out"] == rec["held_out"]
    # what the passes did
    prov = rec["provenance"]
    kinds = [(b["pass"], b["points"]) for b in prov["passes"]]
    assert kinds[0] == (0, n0) and len(kinds) == 2  # the N^-1/2 law holds exactly: pass 2 had nothing to do
    low = sum(1 for s in A.node_scenes() if noise_scale(s.restitution) / 1000 > A.TARGET)
    assert kinds[1][1] == low
    assert prov["above_target"] == [] and prov["failed_nodes"] == [] and prov["collapse_model"] == "slide"
    assert prov["seed"] == 5 and prov["version"] and "needlebath atlas --out" in prov["command"]
    # every point's CPU once: the interrupted call left no record
    assert prov["cpu_seconds"] == pytest.approx((sum(c[1] for c in CALLS) - first[-1][1]) * 1e-9)
    atlas = A.Atlas.from_dict(rec)
    rel = np.maximum(atlas.gamma_T_err / atlas.gamma_T, atlas.gamma_R_err / atlas.gamma_R)
    assert rel.max() <= A.TARGET
    # the held-out scenes, at 4x their nearest node, measure the interpolation error
    held = rec["held_out"]
    assert held["summary"]["count"] == len(A.HELD_OUT) == len(held["scenes"])
    nodes = {s: (int(round(atlas.collisions[A.ALPHAS.index(s.restitution), A.MASS_RATIOS.index(s.mass_ratio),
                                            A.INERTIAS.index(s.inertia)]))) for s in A.node_scenes()
             if s.inertia in A.INERTIAS}  # the held-out scenes are sized from the base grid's nodes
    for s, row in zip(A.HELD_OUT, held["scenes"]):
        assert row["collisions"] == 4 * nodes[A.nearest_node(s)]
    for q in ("gamma_T", "gamma_R"):
        assert held["summary"][q]["within_3"] >= 0.9 and held["summary"][q]["max_abs_relative"] < 0.005


def test_a_later_top_up_pass_leaves_the_held_out_scenes_as_they_are(stand_in, tmp_path, monkeypatch):
    first = A.build(tmp_path, seed=2, workers=1, passes=2, held_out=True)
    calls = len(CALLS)
    # pass 2 gets work (the stand-in's N^-1/2 law is exact, so it has none of its own); the
    # held-out scenes stay sized from pass 1
    own = A.topup_points
    monkeypatch.setattr(A, "topup_points", lambda pooled, repeat: own(pooled, repeat) if repeat < 2 else
                        [A.node_point(s, 10**7, repeat) for s in list(pooled)[:40]])
    again = A.build(tmp_path, seed=2, workers=1, passes=3, held_out=True)
    passes = again["provenance"]["passes"]
    assert len(passes) == 3 and passes[2]["points"] > 0 and len(CALLS) == calls + passes[2]["points"]
    assert [r["collisions"] for r in again["held_out"]["scenes"]] == [r["collisions"] for r in first["held_out"]["scenes"]]
    assert again["nodes"] != first["nodes"]


def test_the_same_seed_gives_the_same_atlas_whatever_the_run(stand_in, tmp_path):
    a = A.build(tmp_path / "a", seed=1, workers=1, passes=1, held_out=False)
    b = A.build(tmp_path / "b", seed=1, workers=2, passes=1, held_out=False)  # a process pool
    c = A.build(tmp_path / "c", seed=2, workers=1, passes=1, held_out=False)
    assert a["nodes"] == b["nodes"] and a["nodes"] != c["nodes"]
    assert a["provenance"]["above_target"] and len(a["provenance"]["passes"]) == 1


def test_the_command_builds_and_resumes(stand_in, tmp_path, capsys):
    from needlebath.cli import main
    out = tmp_path / "run"
    assert main(["atlas", "--out", str(out), "--passes", "1", "--no-held-out", "--workers", "1", "--quiet"]) == 0
    line = capsys.readouterr().out
    assert f"wrote {out}/atlas.json (702 nodes" in line  # 468 of the base grid, 234 more of the refinement
    n = len(CALLS)
    assert main(["atlas", "--out", str(out), "--passes", "1", "--no-held-out", "--workers", "1", "--quiet"]) == 0
    assert len(CALLS) == n == 702
    assert A.Atlas.load(out / "atlas.json").provenance["passes"][0]["points"] == 702


# --- bad input ---------------------------------------------------------------------------------

def test_bad_inputs_are_one_line_errors(tmp_path, capsys):
    atlas = A.Atlas.from_dict(A.assemble(exact_pooled()))
    for args, words in (((0.5, 200.0, 0.1), "mass ratio m/M = 200 is outside the atlas range [0.01, 100]"),
                        ((0.5, 1.0, 0.01), "inertia I/(M L^2) = 0.01 is outside the atlas range [0.0625, 1]"),
                        ((1.2, 1.0, 0.1), "restitution alpha = 1.2 is outside the atlas range [0, 1]"),
                        (([0.5, -0.1, -0.2], 1.0, 0.1), "(2 of 3 queries)"),
                        ((0.5, 0.0, 0.1), "mass ratio m/M must be positive"),
                        ((float("nan"), 1.0, 0.1), "must be finite")):
        with pytest.raises(InputError, match=None) as exc:
            atlas.interpolate(*args)
        assert words in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(InputError, match="incomplete: 1 of 504 nodes"):
        pooled = exact_pooled()
        pooled[A.node_scenes()[5]] = None
        A.Atlas.from_dict(A.assemble(pooled))
    with pytest.raises(InputError, match="not a needlebath atlas"):
        A.Atlas.from_dict({"format": "other"})
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError, match="is not JSON"):
        A.Atlas.load(tmp_path / "bad.json")
    with pytest.raises(InputError, match="cannot read the atlas"):
        A.Atlas.load(tmp_path / "missing.json")
    for bad in (0, 1.5, True):
        with pytest.raises(InputError, match="passes must be a whole number >= 1"):
            A.build(tmp_path, passes=bad)
    with pytest.raises(InputError):
        A.topup_collisions(float("nan"), 10)
    with pytest.raises(InputError):
        A.topup_collisions(0.01, 0)
    (tmp_path / "file").write_text("")
    from needlebath.cli import main
    assert main(["atlas", "--out", str(tmp_path / "file"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("needlebath atlas: error:") and "\n" not in err
    with pytest.raises(SystemExit) as exit_:
        main(["atlas", "--out", str(tmp_path), "--passes", "0"])
    assert exit_.value.code == 2 and "passes must be in [1" in capsys.readouterr().err


def test_the_excess_relative_error_brings_the_reduced_chi_square_to_one():
    rel = np.array([0.003, -0.001, 0.0005, 0.002])
    s = np.array([0.001, 0.001, 0.002, 0.0005])
    e = A.excess_relative(rel, s)
    # by hand: the root of mean(rel^2 / (s^2 + e^2)) = 1
    assert np.mean(rel ** 2 / (s ** 2 + e ** 2)) == pytest.approx(1.0, rel=1e-12)
    assert 0 < e < np.abs(rel).max()
    # the precise scene's difference is not hidden by the imprecise ones
    loud = np.array([0.0, 0.0, 0.0, 0.003])
    wide = np.array([0.01, 0.01, 0.01, 0.0003])
    assert A.excess_relative(loud, wide) > 0.001 and np.mean(loud ** 2) - np.mean(wide ** 2) < 0
    assert A.excess_relative(rel / 10, s) == 0.0  # explained by the error bars: none
    assert A.excess_relative([], []) == 0.0
