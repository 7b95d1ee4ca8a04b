"""Invariants of the event-driven MD: conservation, equipartition, walls, no crossing."""

import math

import numpy as np
import pymunk
import pytest
from scipy import stats

from needlebath import explicit_md
from needlebath.explicit_md import _events
from needlebath.explicit_md import _layout
from needlebath.explicit_md import Replica
from needlebath.scene import Scene

from helpers import rings


def replica(alpha=1.0, density=1.0, box=8.0, walls="thermal", seed=0, vc=0.01, far_bath="explicit", **kw):
    """A replica of the explicit window (every point simulated, the reference of the
    needle-disk bath)."""
    return Replica(Scene(alpha, density=density), box, walls, np.random.SeedSequence(seed), vc,
                   far_bath=far_bath, **kw)


def test_specular_elastic_conserves_energy_and_momentum_balance():
    """alpha = 1, specular walls: the total energy is conserved to roundoff; the total
    momentum changes only by the impulses the walls give (each wall hit reverses one
    component), so P(t) - P(0) - sum of wall impulses = 0 to roundoff."""
    rep = replica(alpha=1.0, walls="specular", box=8.0, vc=0.0, bath=False)
    e0 = rep.total_energy()
    p0 = rep.total_momentum()
    for _ in range(5):
        rep.advance(10_000)
    e1 = rep.total_energy()
    p1 = rep.total_momentum()
    impulse = np.array([rep.acc[_layout.A_PXW], rep.acc[_layout.A_PYW]])
    assert rep.acc[_layout.A_COLL] >= 50_000
    assert rep.acc[_layout.A_RECENTRE] > 10  # the window followed the needle, velocities kept
    assert abs(e1 - e0) / e0 < 1e-12
    scale = math.sqrt(2 * e0)  # momentum scale
    assert np.all(np.abs(p1 - p0 - impulse) < 1e-11 * scale * math.sqrt(rep.acc[_layout.A_WALLS]))
    assert rep.acc[_layout.A_ANOM] == 0


def test_collision_rule_matches_reference_and_conserves():
    """A single kernel collision against the plain reference rule (needlebath.reference.contact),
    and what it must conserve whatever alpha: momentum M v + m v_p and angular momentum
    about the origin I omega + M x x v + m x_p x v_p (the impulse acts at the contact); the
    relative normal velocity reverses to -alpha g, and the kinetic energy drops by exactly
    (1 - alpha^2) g^2 / (2 (1/m + 1/M + lam^2/I)) (zero at alpha = 1)."""
    from needlebath.reference.contact import collide

    rng = np.random.default_rng(5)
    for _ in range(200):
        alpha = rng.uniform(0.2, 1.0)
        m = 10 ** rng.uniform(-2, 1)
        inertia = rng.uniform(0.05, 0.2)
        rep = Replica(Scene(alpha, mass_ratio=m, inertia=inertia, density=0.2), 5.0, "thermal",
                      np.random.SeedSequence(int(rng.integers(1 << 30))), 1e-9, bath=False,
                      far_bath="explicit")
        theta = rng.uniform(0, 2 * np.pi)
        lam = rng.uniform(-0.5, 0.5)
        v1 = rng.normal(size=2)
        om = rng.normal() * 3
        v2 = rng.normal(size=2) / math.sqrt(m)
        n = np.array([-np.sin(theta), np.cos(theta)])
        u = np.array([np.cos(theta), np.sin(theta)])
        g = (v1 - v2) @ n + lam * om
        side = 1 if g > 0 else -1  # approaching from that side
        fs = rep.fs
        fs[_layout.S_X:_layout.S_Y + 1] = 0.0
        fs[_layout.S_VX], fs[_layout.S_VY], fs[_layout.S_TH], fs[_layout.S_OM], fs[_layout.S_TN] = v1[0], v1[1], theta, om, 0.0
        rep.point_tables.floats[0, _layout.PX:_layout.PY + 1] = lam * u
        rep.point_tables.floats[0, _layout.PVX:_layout.PVY + 1] = v2
        rep.point_tables.floats[0, _layout.PT] = 0.0
        rep.point_tables.ints[0, _layout.SIDE] = side
        _events.collide(0, 0.0, fs, rep.fp, rep.acc, rep.point_tables.floats, rep.point_tables.ints)
        r1, rom, r2 = collide(v1, om, v2, theta, lam, alpha, m, 1.0, inertia)
        w1 = np.array([fs[_layout.S_VX], fs[_layout.S_VY]])
        w2 = rep.point_tables.floats[0, _layout.PVX:_layout.PVY + 1].copy()
        wom = fs[_layout.S_OM]
        np.testing.assert_allclose([*w1, wom], [*r1, rom], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(w2, r2, rtol=1e-12, atol=1e-12)
        # conservation laws of the kernel's own output (M = 1, needle centre at the origin)
        scale = abs(g) + np.abs(v1).sum() + m * np.abs(v2).sum() + abs(om)
        np.testing.assert_allclose(w1 + m * w2, v1 + m * v2, rtol=0, atol=1e-13 * scale)
        xp = lam * u  # the point sits on the needle at the contact
        cross = lambda a, b: a[0] * b[1] - a[1] * b[0]
        assert abs(inertia * wom + m * cross(xp, w2) - inertia * om - m * cross(xp, v2)) < 1e-13 * scale
        g1 = (w1 - w2) @ n + lam * wom
        assert g1 == pytest.approx(-alpha * g, rel=1e-10, abs=1e-13 * scale)
        energy = lambda a, b, c: 0.5 * a @ a + 0.5 * inertia * b * b + 0.5 * m * c @ c
        loss = (1 - alpha ** 2) * g * g / (2 * (1 / m + 1 + lam * lam / inertia))
        e0 = energy(v1, om, v2)
        assert energy(w1, wom, w2) == pytest.approx(e0 - loss, rel=1e-12, abs=1e-14 * e0)


def test_elastic_thermal_walls_equipartition():
    """alpha = 1 with thermal walls: gamma_T = gamma_R = 1 (equilibrium)."""
    r = explicit_md.run(Scene(1.0, density=1.0), 160_000, replicas=8, seed=3)
    for est in (r.gamma_T, r.gamma_R, r.gamma_normal, r.gamma_axial):
        assert abs(est.value - 1.0) <= 4 * est.error  # k = 4
        assert est.error < 0.03
    # the bath is in equilibrium everywhere, even next to the needle
    b = r.bath
    ok = np.isfinite(b.density_err) & (b.density_err > 0)
    assert np.all(np.abs(b.density[ok] - 1.0) <= 5 * b.density_err[ok] + 0.01)  # k = 5 (+1 % bins)
    assert np.all(np.abs(b.temperature[ok] - 1.0) <= 5 * b.temperature_err[ok] + 0.01)  # k = 5
    assert r.diagnostics["anomalies"] == 0


def test_reemitted_velocities_are_flux_weighted():
    """Thermal walls: normal component Rayleigh (density ~ v exp(-m v^2 / 2T)), tangential
    Gaussian N(0, T/m). KS tests at significance 1e-3 with a fixed seed; a plain
    Maxwellian normal component (the classic mistake) is rejected. The explicit window: the
    needle-disk bath re-emits nothing at the wall (a point that reaches it is dropped, and
    the fresh entries into the needle's disk stand for the lines the wall emits)."""
    m = 2.0
    r = explicit_md.run(Scene(0.7, mass_ratio=m, density=1.0, temperature=1.5), 6000, replicas=2,
                        seed=8, bath=False, far_bath="explicit")
    v = r.reemitted
    assert len(v) >= 5000
    sig = math.sqrt(1.5 / m)
    assert stats.kstest(v[:, 0] / sig, stats.rayleigh.cdf).pvalue > 1e-3
    assert stats.kstest(v[:, 1] / sig, stats.norm.cdf).pvalue > 1e-3
    assert stats.kstest(v[:, 0] / sig, stats.halfnorm.cdf).pvalue < 1e-6


def _slab_groups(b, groups):
    """Mean slab temperature and its error over groups of slab indices."""
    out = []
    for g in groups:
        out.append((b.box_temperature[g].mean(), math.sqrt(np.sum(b.box_temperature_err[g] ** 2)) / len(g)))
    return out


def test_bath_far_from_the_needle_explicit_window():
    """Explicit 16 L window, n L^2 = 1, 8 replicas x 7500 collisions, seed 4; the profiles
    rebinned into rings r in [2, 3), [3, 4) and slab groups (error bars ~0.3-0.5 %).

    alpha = 1 (control): the bath is at n and T in both rings, k = 4, no allowance
    (measured T -0.15(37) %, +0.31(41) %). alpha = 0.5: the density is uniform (rings
    and the slabs near the walls, k = 4), but the bath is cooled by the needle far beyond
    2 L: measured -3.8(4) % and -3.2(4) % in the two rings, -3.7(3) % in the four central
    slabs against -0.7(3) % in the four next to the walls. The
    scattered, cooled points cross the window until a wall re-emits them (a 2D scattered
    flux decays only like 1/r); the old allowance of 3 % + 4 error bars per annulus hid it.
    Here: cooler than T by 1.5-6 % in the rings, and warmer next to the walls than in
    the centre (k = 4)."""
    edges = [2.0, 3.0, 4.0]
    el = explicit_md.run(Scene(1.0, density=1.0), 60_000, replicas=8, seed=4, box=16.0, far_bath="explicit")
    d, de, T, Te = rings(el.bath, edges)
    assert np.all(np.abs(d - 1) <= 4 * de) and np.all(np.abs(T - 1) <= 4 * Te)  # k = 4
    assert np.all(de < 0.01) and np.all(Te < 0.01)
    r = explicit_md.run(Scene(0.5, density=1.0), 60_000, replicas=8, seed=4, box=16.0, far_bath="explicit")
    b = r.bath
    d, de, T, Te = rings(b, edges)
    assert np.all(np.abs(d - 1) <= 4 * de)  # k = 4
    assert np.all((T < 0.985) & (T > 0.94)), T
    # the cooled, slow points gather near the needle (docs/physics.md "Invariants and legitimate disagreements": depletion and cooling)
    assert b.temperature[0] < 0.9
    walls, centre = _slab_groups(b, [[0, 1, 18, 19], [8, 9, 10, 11]])
    assert walls[0] - centre[0] > 4 * math.hypot(walls[1], centre[1])  # k = 4
    edge = np.abs(b.box_x) > 5.0
    nd = b.box_density[edge].mean()
    assert abs(nd - 1) <= 4 * math.sqrt(np.sum(b.box_density_err[edge] ** 2)) / edge.sum()  # k = 4


def test_no_point_crosses_the_needle_pymunk():
    """Along sampled trajectories no point crosses the segment: in the needle's frame
    (pymunk Body.world_to_local) a point over the segment never changes side between two
    samples dt = 2e-3 apart. Run at alpha = 0.3 so that sustained contacts occur."""
    rep = replica(alpha=0.3, density=2.0, box=6.0, seed=9, vc=0.01, bath=False)
    rep.advance(200)
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    seg = pymunk.Segment(body, (-0.5, 0.0), (0.5, 0.0), 0.0)
    t = rep.time
    prev = None
    checked = 0
    on_segment = 0
    c0 = rep.acc[_layout.A_COLL] + rep.acc[_layout.A_REG]
    for _ in range(4000):
        t += 2e-3
        rep.advance(10**9, t_stop=t)
        nd = rep.needle_state(t)
        pos, _ = rep.points(t)
        body.position = (nd["x"], nd["y"])
        body.angle = nd["theta"]
        seg.cache_bb()
        near = np.nonzero(np.hypot(pos[:, 0] - nd["x"], pos[:, 1] - nd["y"]) < 0.6)[0]
        local = {}
        for i in near:
            q = body.world_to_local(tuple(pos[i]))
            if abs(q.x) < 0.45:
                local[i] = q.y
                if seg.point_query(tuple(pos[i])).distance < 1e-3:
                    on_segment += 1
        if prev is not None:
            for i, y in local.items():
                if i in prev and abs(y) > 1e-9 and abs(prev[i]) > 1e-9:
                    checked += 1
                    assert np.sign(y) == np.sign(prev[i]), f"point {i} crossed the needle at t={t}"
        prev = local
    assert rep.acc[_layout.A_COLL] + rep.acc[_layout.A_REG] - c0 > 50
    assert checked > 1000 and on_segment > 0


def test_same_result_whatever_the_workers():
    s = Scene(0.8, density=0.5)
    a = explicit_md.run(s, 6000, replicas=3, seed=21, workers=1)
    b = explicit_md.run(s, 6000, replicas=3, seed=21, workers=2)
    assert a.gamma_T == b.gamma_T and a.gamma_R == b.gamma_R
    np.testing.assert_array_equal(a.replica_gamma_T, b.replica_gamma_T)
    c = explicit_md.run(s, 6000, replicas=3, seed=22, workers=1)
    assert c.gamma_T != a.gamma_T


def test_event_budget_raises_instead_of_stalling():
    rep = replica(alpha=0.5)
    with pytest.raises(RuntimeError, match="event budget"):
        rep.advance(10_000, max_events=100)


def test_needle_drifts_far_and_never_meets_a_wall():
    """Dilute bath: the needle flies ~7 L between collisions; the window follows it."""
    r = explicit_md.run(Scene(0.9, density=0.1), 4000, replicas=2, seed=5, box=6.0)
    assert r.diagnostics["recentrings"] > 1000
    assert r.diagnostics["anomalies"] == 0


def test_result_record():
    r = explicit_md.run(Scene(0.5, density=0.5), 3000, replicas=2, seed=1, histograms=True)
    d = r.to_dict()
    for key in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions", "wall_seconds",
                "collisions_per_second", "recollision_fraction", "contact_time_fraction", "box",
                "walls", "burn_in_time", "burn_in_collisions", "bath", "seed", "version", "scene"):
        assert key in d
    assert d["parameters"]["collapse_speed"] == 0.01 and d["method"] == "md"
    assert d["collisions"] >= 3000
    h = r.histograms["omega"]
    assert abs(np.sum(h.density * np.diff(h.edges)) - 1.0) < 1e-3
    # the histogram's variance (time-grid samples) is the time-averaged omega^2
    assert abs(h.variance.value * Scene(0.5).inertia - r.gamma_R.value) < 0.05


def test_heavy_needle_agrees_with_the_dilute_encounter_limit():
    """m/M = 0.01, I = 1/12 in a dilute bath (n L^2 = 0.1). A light point on the leading
    face of the turning needle is struck again (~5 % of the collisions), which the
    paper's Boltzmann equation (contact DSMC) omits and the dilute limit of the MD, the
    encounter operator, keeps. The MD (8e5 collisions, error bars ~0.8 %) agrees with the
    encounter DSMC within k = 4 combined error bars (~4 %; the old comparison with the
    contact DSMC at 8e4 collisions allowed ~15 %), and so do their recollision fractions;
    the contact DSMC's gamma_R is higher than the encounter's (measured +5.1 %, 6.3
    combined error bars: the deficit tests/test_md_slow.py measures for the MD)."""
    from needlebath import dsmc

    s = Scene(0.5, mass_ratio=0.01, density=0.1)
    r = explicit_md.run(s, 800_000, replicas=8, seed=2)
    # the MD's own collapse model (hops at its v_c), so that the recollision counts mean the same
    enc = dsmc.run(s, 2_000_000, replicas=8, seed=2, operator="encounter", collapse="hops")
    con = dsmc.run(s, 2_000_000, replicas=8, seed=2)
    assert abs(r.gamma_T.deviation(enc.gamma_T)) <= 4  # k = 4
    assert abs(r.gamma_R.deviation(enc.gamma_R)) <= 4  # k = 4
    assert r.gamma_T.error < 0.015 * r.gamma_T.value and r.gamma_R.error < 0.015 * r.gamma_R.value
    assert abs(r.recollision_fraction.deviation(enc.recollision_fraction)) <= 4  # k = 4
    assert 0.03 < r.recollision_fraction.value < 0.08
    assert con.gamma_R.deviation(enc.gamma_R) > 4  # k = 4: the contact operator rotates hotter
    assert r.diagnostics["anomalies"] == 0


def test_relaxation_agrees_with_the_dilute_encounter_limit():
    """alpha = 0.5, M = m, n L^2 = 0.1, a hot needle (gamma = 2, 2): the MD ensemble
    (20 000 replicas) follows the encounter-operator DSMC (the exact dilute limit, 50 000
    replicas) at t = 5, 15, 40 within k = 4 combined error bars (3.5-3.7 % for gamma_T,
    5.3-5.7 % for gamma_R; the old test, alpha = 1 with 48 replicas, allowed 54 % and
    106 %). Measured: within 1.7 error bars. The contact-operator DSMC (the paper's
    Boltzmann equation, no recollisions) is the negative control: its gamma_R is 11.4 %
    and 9.9 % lower at t = 5, 15 (8.1 and 6.6 combined error bars)."""
    from needlebath import dsmc

    scene = Scene(0.5, density=0.1)
    times = [0.0, 5.0, 15.0, 40.0]
    r = explicit_md.relax(scene, 2.0, 2.0, times, replicas=20_000, seed=6)
    enc = dsmc.relax(scene, 2.0, 2.0, times, replicas=50_000, seed=6, operator="encounter")
    con = dsmc.relax(scene, 2.0, 2.0, times, replicas=50_000, seed=6)
    for k in range(1, 4):
        assert abs(r.gamma_T[k] - enc.gamma_T[k]) <= 4 * math.hypot(r.gamma_T_err[k], enc.gamma_T_err[k])  # k = 4
        assert abs(r.gamma_R[k] - enc.gamma_R[k]) <= 4 * math.hypot(r.gamma_R_err[k], enc.gamma_R_err[k])  # k = 4
        assert r.gamma_T_err[k] < 0.01 * r.gamma_T[k] and r.gamma_R_err[k] < 0.015 * r.gamma_R[k]
    for k in (1, 2):
        assert r.gamma_R[k] - con.gamma_R[k] > 4 * math.hypot(r.gamma_R_err[k], con.gamma_R_err[k])  # k = 4
    # t = 0 holds the initial draws
    assert abs(r.gamma_T[0] - 2.0) <= 4 * r.gamma_T_err[0]  # k = 4
    assert abs(r.gamma_R[0] - 2.0) <= 4 * r.gamma_R_err[0]  # k = 4


def test_relax_inputs_and_workers():
    a = explicit_md.relax(Scene(0.7, density=0.5), 1.0, 1.0, [0.0, 2.0], replicas=4, seed=1, workers=1)
    b = explicit_md.relax(Scene(0.7, density=0.5), 1.0, 1.0, [0.0, 2.0], replicas=4, seed=1, workers=2)
    np.testing.assert_array_equal(a.gamma_T, b.gamma_T)
    from needlebath.scene import InputError
    with pytest.raises(InputError, match="times"):
        explicit_md.relax(Scene(0.7), 1.0, 1.0, [1.0, 0.5])
    with pytest.raises(InputError, match="gamma_T0"):
        explicit_md.relax(Scene(0.7), -1.0, 1.0, [1.0])


def _coverage(replicas, seeds=120, collisions=4000):
    """|value - 1| / error of gamma_T and gamma_R over many short elastic runs (alpha = 1,
    M = m, n L^2 = 1: the exact answer is 1), the fraction beyond k = 2 and the rms."""
    z = []
    for s in range(seeds):
        r = explicit_md.run(Scene(1.0, density=1.0), collisions, replicas=replicas, seed=1000 + s,
                            burn_in_collisions=100, bath=False)
        z += [(r.gamma_T.value - 1.0) / r.gamma_T.error, (r.gamma_R.value - 1.0) / r.gamma_R.error]
    z = np.abs(np.array(z))
    return int(np.sum(z > 2.0)), float(np.sqrt(np.mean(z ** 2)))


@pytest.mark.parametrize("replicas", [1, 4])
def test_error_bars_cover(replicas):
    """Coverage of the MD error bars (the DSMC's few-replica rule: blocking alone for one
    replica, the larger of the replica and blocking errors for four). 60 seeds x 2
    quantities: a correct error bar leaves 4.6 % of the intervals beyond k = 2 (11 of
    240, binomial sd 3.2) and an rms |z| of 1 (sd ~ 0.05). Measured over 600 seeds at
    R = 1 (4000 collisions): 5.5 % misses, rms 1.07 (the needle-disk bath; 6.6 %, 1.08
    with the previous implicit bath); the plain replica error at R = 4 (t with 3 degrees of
    freedom) misses about 15 %."""
    misses, rms = _coverage(replicas)
    assert misses <= 24  # k = 2 intervals: at most 10 % of 240 (binomial 4 sd above 11)
    assert 0.8 < rms < 1.25  # 4-5 sd (0.046) of the rms of 240 unit normals


def test_one_replica_gives_a_blocking_error():
    r = explicit_md.run(Scene(0.5, mass_ratio=1.0, density=1.0), 20_000, replicas=1, seed=7, bath=False)
    for q in ("gamma_T", "gamma_R"):
        info = r.error_bars[q]
        assert info["method"] == "blocking" and info["degrees_of_freedom"] > 100
        assert 0 < getattr(r, q).error < 0.05 and math.isnan(info["replica_error"])
    assert r.to_dict()["error_bars"]["gamma_R"]["method"] == "blocking"
    # with >= 10 replicas the error is the replica standard error
    r10 = explicit_md.run(Scene(0.5, mass_ratio=1.0, density=1.0), 10_000, replicas=10, seed=7, bath=False)
    assert r10.error_bars["gamma_T"]["method"] == "replicas"
    # the replica standard error of the time-weighted mean (replicas of equal collision counts
    # last about equally long: within a few % of the plain standard error)
    assert r10.gamma_T.error == pytest.approx(np.std(r10.replica_gamma_T, ddof=1) / math.sqrt(10), rel=0.05)
    assert r10.error_bars["gamma_T"]["replica_error"] == r10.gamma_T.error


def test_progress_is_reported_up_to_one():
    seen = []
    explicit_md.run(Scene(0.9, density=0.5), 4000, replicas=2, seed=1, progress=seen.append)
    assert seen and seen[-1] == pytest.approx(1.0)
    assert all(b >= a for a, b in zip(seen, seen[1:]))


def test_temperature_only_sets_the_velocity_scale():
    """gamma_T, gamma_R and the collision frequency per L sqrt(M/T) do not depend on the
    bath temperature (every MD length and speed parameter, v_c included, scales with
    sqrt(T))."""
    a = explicit_md.run(Scene(0.7, density=0.5, temperature=1.0), 60_000, replicas=6, seed=12)
    b = explicit_md.run(Scene(0.7, density=0.5, temperature=4.0), 60_000, replicas=6, seed=13)
    assert abs(a.gamma_T.deviation(b.gamma_T)) <= 4  # k = 4
    assert abs(a.gamma_R.deviation(b.gamma_R)) <= 4  # k = 4
    # per unit time L sqrt(M/T), the collision frequency does not depend on T either
    assert abs(a.collision_frequency.deviation(b.collision_frequency)) <= 4  # k = 4


def test_relax_records_its_cost_and_provenance():
    """explicit_md.relax tells what it simulated (collisions, events, seconds) and where it
    came from (seed, version, parameters), as every result must."""
    scene = Scene(0.5, density=0.5)
    rel = explicit_md.relax(scene, 2.0, 0.5, [0.0, 0.5, 1.0], replicas=4, seed=7)
    assert rel.replicas == 4 and rel.scene == scene
    assert rel.cost.collisions > 0 and rel.cost.events > rel.cost.collisions
    assert rel.cost.wall_seconds > 0 and rel.provenance.seed == 7
    d = rel.to_dict()
    assert d["method"] == "md" and d["task"] == "relax" and d["collisions"] == rel.cost.collisions
    assert d["parameters"]["gamma_T0"] == 2.0 and d["parameters"]["far_bath"] == "implicit"
    again = explicit_md.relax(scene, 2.0, 0.5, [0.0, 0.5, 1.0], replicas=4, seed=7, workers=2)
    assert np.array_equal(again.gamma_T, rel.gamma_T) and again.cost.collisions == rel.cost.collisions


def test_cooled_wake_falls_off_like_one_over_r():
    """Away from an inelastic needle the bath is cooled by the points the needle has
    scattered: in two dimensions their outgoing flux spreads over a circle, so their share
    of the bath, and the temperature deficit 1 - T(r)/T, fall off like 1/r, and r (1 - T)
    is constant. Implicit bath, alpha = 0.5, n L^2 = 1, 32 L window, 2e5 collisions over
    8 replicas, seed 3: r (1 - T) = 0.092(2), 0.096(4), 0.092(5), 0.099(6) L in the rings
    centred at 0.75, 1.25, 1.75, 2.25 L (a 1/r^2 law would fall threefold). Each ring is
    held to the weighted mean at k = 4, and the deficit at 2.25 L must be there (k = 4);
    at alpha = 1 the bath is at T (test_bath_far_from_the_needle_explicit_window)."""
    r = explicit_md.run(Scene(0.5, density=1.0), 200_000, replicas=8, seed=3, workers=2, box=32.0)
    rad = np.asarray(r.bath.radii)
    T, Te = np.asarray(r.bath.temperature), np.asarray(r.bath.temperature_err)
    prod, err = [], []
    for lo in (0.5, 1.0, 1.5, 2.0):
        m = (rad >= lo) & (rad < lo + 0.5)
        w = 1.0 / Te[m] ** 2
        t_ring, e_ring = float(np.sum(T[m] * w) / w.sum()), float(1.0 / math.sqrt(w.sum()))
        prod.append((1.0 - t_ring) * (lo + 0.25))
        err.append(e_ring * (lo + 0.25))
    prod, err = np.array(prod), np.array(err)
    w = 1.0 / err ** 2
    mean = float(np.sum(prod * w) / w.sum())
    assert np.all(np.abs(prod - mean) <= 4 * np.hypot(err, 1.0 / math.sqrt(w.sum()))), (prod, err)  # k = 4
    assert prod[-1] > 4 * err[-1]  # the wake is there at 2.25 L (k = 4)


@pytest.mark.parametrize("far_bath", ["implicit", "explicit"])
def test_cost_counts_encounters(far_bath):
    """Cost.encounters counts passages through the needle's disk with at least one contact.
    Every collision is the first of its encounter or a recollision, and a recollision is
    either within the encounter or by a point that comes back (a new encounter), so
    1 - encounters / collisions <= recollision_fraction, with equality up to the returning
    points (measured at alpha = 0.5, n L^2 = 0.1: 0.413 against 0.418)."""
    r = explicit_md.run(Scene(0.5, density=0.1), 40_000, replicas=2, seed=3, far_bath=far_bath, box=8.0,
                        bath=False)
    c, e = r.cost.collisions, r.cost.encounters
    assert 0 < e <= c
    gap = r.recollision_fraction.value - (1 - e / c)
    assert -1e-12 <= gap < 0.02
