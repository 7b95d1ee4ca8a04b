"""First-contact prediction of a point and a turning needle: numba kernel against a
brute-force scan (plain numpy), and pymunk geometry at every predicted contact."""

import math

import numpy as np
import pymunk
import pytest

from needlebath.explicit_md import _events
from needlebath.explicit_md import _layout
from needlebath.explicit_md import _schedule
from needlebath.reference.contact import collide, disk_window, first_contact_scan, signed_distance

HALF = 0.5
EPS = 1e-12


def kernel(p, dv, theta, omega, side, t0, t1):
    return _schedule.first_contact(p[0], p[1], dv[0], dv[1], theta, omega, float(side), t0, t1, HALF, EPS)


def pymunk_distance(p, dv, theta, omega, t):
    """Distance of the point to the needle segment at time t, by pymunk (geometry only)."""
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.position = (0.0, 0.0)
    body.angle = theta + omega * t
    seg = pymunk.Segment(body, (-HALF, 0.0), (HALF, 0.0), 0.0)
    seg.cache_bb()
    x = p[0] + dv[0] * t
    y = p[1] + dv[1] * t
    return seg.point_query((x, y)).distance


def side_at_entry(p, dv, theta, omega, t_in):
    d, _ = signed_distance(p, dv, theta, omega, t_in)
    return 1.0 if d > 0 else -1.0


def check_case(p, dv, theta, omega, side, t0, t1, stats):
    tk, status = kernel(p, dv, theta, omega, side, t0, t1)
    assert status != 2, "search suspended: too many steps"
    grid = 40_001 if t1 - t0 < 50 else 400_001
    tr = first_contact_scan(p, dv, theta, omega, side, t0, t1, grid=grid)
    if status == 1:
        # a real contact: on the segment (pymunk) and no root before it (the scan)
        assert pymunk_distance(p, dv, theta, omega, tk) < 1e-9
        if tr is None:
            # a dip shorter than the grid spacing: accept only a genuine root
            d, lam = signed_distance(p, dv, theta, omega, tk)
            assert abs(d) < 1e-10 and abs(lam) <= HALF + 1e-9
            stats["kernel_only"] += 1
        else:
            assert tk <= tr + 1e-7, (tk, tr)
            assert abs(tk - tr) < 1e-6, (tk, tr)
            stats["agree"] += 1
    else:
        assert tr is None, f"kernel missed a contact at {tr} (window {t0}, {t1})"
        stats["none"] += 1
    return tk if status == 1 else None


def random_case(rng, omega_scale):
    r = rng.uniform(0.55, 2.0)
    phi = rng.uniform(0, 2 * np.pi)
    p = np.array([r * np.cos(phi), r * np.sin(phi)])
    dv = rng.normal(size=2) * rng.choice([0.05, 1.0, 5.0])
    theta = rng.uniform(0, 2 * np.pi)
    omega = rng.normal() * omega_scale
    return p, dv, theta, omega


def test_random_cases_match_brute_force():
    rng = np.random.default_rng(12345)
    stats = {"agree": 0, "none": 0, "kernel_only": 0}
    tested = 0
    while tested < 2500:
        p, dv, theta, omega = random_case(rng, rng.choice([0.0, 1.0, 4.0, 30.0]))
        w = disk_window(p, dv, HALF)
        if w is None or w[1] <= 0:
            continue
        t_in, t_out = max(w[0], 0.0), w[1]
        side = side_at_entry(p, dv, theta, omega, t_in)
        check_case(p, dv, theta, omega, side, t_in, t_out, stats)
        tested += 1
    assert stats["agree"] > 500 and stats["none"] > 200  # both outcomes well exercised
    assert stats["kernel_only"] <= 0.01 * tested


def constructed(rng, lam_star, g_scale, omega_scale):
    """A point that reaches the axis at lam_star at time tau with approach speed ~ g_scale."""
    tau = rng.uniform(0.05, 1.0)
    theta_c = rng.uniform(0, 2 * np.pi)
    omega = rng.normal() * omega_scale
    u = np.array([np.cos(theta_c), np.sin(theta_c)])
    n = np.array([-np.sin(theta_c), np.cos(theta_c)])
    side = rng.choice([-1.0, 1.0])
    # relative normal velocity at the contact: d' = dv.n - omega lam = -side * g
    g = g_scale * rng.uniform(0.2, 1.0)
    tangential = rng.normal() * 1.5
    dv = (omega * lam_star - side * g) * n + tangential * u
    p0 = lam_star * u - dv * tau
    return p0, dv, theta_c - omega * tau, omega, side, tau


@pytest.mark.parametrize("kind", ["tip", "grazing", "fast_spin"])
def test_constructed_contacts(kind):
    rng = np.random.default_rng({"tip": 1, "grazing": 2, "fast_spin": 3}[kind])
    stats = {"agree": 0, "none": 0, "kernel_only": 0}
    hits = 0
    for _ in range(600):
        if kind == "tip":
            lam = rng.choice([-1, 1]) * HALF * (1 - 10 ** rng.uniform(-9, -3))
            p, dv, theta, omega, side, tau = constructed(rng, lam, 1.0, 3.0)
        elif kind == "grazing":
            lam = rng.uniform(-0.45, 0.45)
            p, dv, theta, omega, side, tau = constructed(rng, lam, 1e-2, 1.0)
        else:
            lam = rng.uniform(-HALF, HALF)
            p, dv, theta, omega, side, tau = constructed(rng, lam, 1.0, 40.0)
        w = disk_window(p, dv, HALF)
        if w is None:
            continue
        t_in, t_out = max(w[0], 0.0), w[1]
        s = side_at_entry(p, dv, theta, omega, t_in)
        tk = check_case(p, dv, theta, omega, s, t_in, t_out, stats)
        if tk is not None:
            hits += 1
            # the constructed contact is a contact: nothing is found after it
            assert tk <= tau + 1e-7
    assert hits > 300


def test_point_at_rest_is_swept():
    """A point at rest relative to the needle centre inside its disk is hit by the turning needle."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        r = rng.uniform(0.01, HALF)
        phi = rng.uniform(0, 2 * np.pi)
        p = np.array([r * np.cos(phi), r * np.sin(phi)])
        theta = rng.uniform(0, 2 * np.pi)
        omega = rng.choice([-1, 1]) * rng.uniform(0.1, 10)
        d, _ = signed_distance(p, np.zeros(2), theta, omega, 0.0)
        side = 1.0 if d > 0 else -1.0
        tk, status = kernel(p, np.zeros(2), theta, omega, side, 0.0, 4 * np.pi / abs(omega))
        assert status == 1
        # the needle line reaches angle phi (mod pi) first: exact answer
        target = (phi - theta) % np.pi if omega > 0 else (theta - phi) % np.pi
        assert tk == pytest.approx(target / abs(omega), abs=1e-9)
        assert pymunk_distance(p, np.zeros(2), theta, omega, tk) < 1e-9


def test_contact_just_processed_is_skipped():
    """Right after a collision (|d| ~ 1e-16, either sign) the search steps off that root and
    finds the next real contact, as the brute-force scan started just after it does."""
    rng = np.random.default_rng(11)
    stats = {"agree": 0, "none": 0, "kernel_only": 0}
    recollide = 0
    for _ in range(600):
        lam = rng.uniform(-0.49, 0.49)
        p, dv, theta, omega, side, tau = constructed(rng, lam, 1.0, 3.0)
        w = disk_window(p, dv, HALF)
        t_in = max(w[0], 0.0)
        s0 = side_at_entry(p, dv, theta, omega, t_in)
        tk, status = kernel(p, dv, theta, omega, s0, t_in, w[1])
        if status != 1:
            continue
        th = theta + omega * tk
        x = p + dv * tk
        u = np.array([np.cos(th), np.sin(th)])
        lam_c = float(np.clip(x @ u, -HALF, HALF))
        # needle at rest in the lab, point velocity -dv ... use the reference collision rule
        alpha = rng.uniform(0.3, 1.0)
        v1, om1, v2 = collide(np.zeros(2), omega, dv, th, lam_c, alpha, 1.0, 1.0, 1 / 12)
        dv1 = v2 - v1
        w1 = disk_window(x, dv1, HALF + 1e-12)
        t1 = w1[1] if w1 is not None else 0.0
        tk2, status2 = kernel(x, dv1, th, om1, s0, 0.0, t1)
        assert not (status2 == 1 and tk2 < 1e-9), "the contact just processed was found again"
        tr = first_contact_scan(x, dv1, th, om1, s0, 1e-9, t1, grid=40_001)
        if status2 == 1:
            recollide += 1
            if tr is not None:
                assert abs(tk2 - tr) < 1e-6
        else:
            assert tr is None
    assert recollide > 10  # turning needles catch points again: the case is exercised


# ---- counters of the contact rule on constructed two-body encounters ---------------------
def _encounter_replica(alpha, m, inertia, vc, theta, omega, x2, v2=(0.0, 0.0)):
    """A replica with one point, inside the needle's disk, on the side it is on; the needle
    at the origin at rest translationally, turning at omega; specular walls 10 L away."""
    from needlebath import Scene
    from needlebath.explicit_md import Replica

    rep = Replica(Scene(alpha, mass_ratio=m, inertia=inertia, density=1 / 400), 20.0, "specular",
                  np.random.SeedSequence(0), vc, bath=False, n_points=1, far_bath="explicit")
    fs = rep.fs
    fs[_layout.S_X] = fs[_layout.S_Y] = 0.0
    fs[_layout.S_TH] = theta
    fs[_layout.S_TN] = fs[_layout.S_T]
    rep.point_tables.ints[0, :] = 0
    rep.point_tables.active_pos[:] = -1
    rep.cnt[_layout.C_NACT] = _schedule.activate(0, rep.point_tables.active, rep.point_tables.active_pos, 0)
    rep.point_tables.ints[0, _layout.ACT] = 1
    rep.point_tables.ints[0, _layout.IND] = 1
    rep.point_tables.ints[0, _layout.SIDE] = 1 if x2[1] * math.cos(theta) - x2[0] * math.sin(theta) > 0 else -1
    rep.point_tables.floats[0, _layout.PX], rep.point_tables.floats[0, _layout.PY] = x2
    rep.point_tables.floats[0, _layout.PVX], rep.point_tables.floats[0, _layout.PVY] = v2
    rep.point_tables.floats[0, _layout.PT] = fs[_layout.S_T]
    rep.acc[:] = 0.0
    rep.set_needle(0.0, 0.0, omega)
    return rep


@pytest.mark.parametrize("alpha, m, vc, sequence", [
    (1.0, 0.01, 0.0, (3, 0)),     # elastic: the face catches the point twice more
    (0.5, 0.01, 0.01, (6, 66)),   # bouncing on the leading face, then hops to the tip
    (0.5, 1.0, 0.01, (6, 28)),    # M = m
    (0.0, 0.01, 0.01, (1, 117)),  # alpha = 0: every later contact is raised to v_c
])
def test_counters_on_a_swept_point(alpha, m, vc, sequence):
    """A point at rest at r = 0.1 L, 0.4 rad ahead of a needle turning at omega = 3: the
    face strikes it, and (r < 0.2 L) catches it again on its way out. The kernel's
    collision, recollision and hop counters, the contact time and the final velocities
    equal those of the plain two-body stepping of ``needlebath.reference.contact`` (independent
    search and rule). The sequences (collisions, hops) are written next to each case.
    Every collision after the first is a recollision (the point never reaches a wall)."""
    from needlebath.reference.contact import two_body_encounter

    x2 = (0.1 * math.cos(0.4), 0.1 * math.sin(0.4))
    rep = _encounter_replica(alpha, m, 1 / 12, vc, 0.0, 3.0, x2)
    rep.advance(10**6, t_stop=rep.time + 3.0)
    contacts, final = two_body_encounter((0, 0), (0, 0), 0.0, 3.0, x2, (0, 0), restitution=alpha,
                                         collapse_speed=vc, m=m, inertia=1 / 12, t_end=3.0)
    kinds = [c[2] for c in contacts]
    n_coll, n_hop = kinds.count("collision"), kinds.count("hop")
    assert (n_coll, n_hop) == sequence  # the constructed sequence (reference)
    a = rep.acc
    assert a[_layout.A_COLL] == n_coll
    assert a[_layout.A_RECOLL] == n_coll - 1
    assert a[_layout.A_REG] == n_hop
    assert a[_layout.A_ANOM] == 0 and a[_layout.A_NOTAPP] == 0
    # contact time: the intervals that follow a contact leaving slower than v_c
    ref_contact = sum(t1[0] - t0[0] for t0, t1 in zip(contacts, contacts[1:]) if t0[3] <= vc)
    assert a[_layout.A_CONTACT] == pytest.approx(ref_contact, rel=1e-6, abs=1e-9)
    nd = rep.needle_state()
    np.testing.assert_allclose([nd["vx"], nd["vy"], nd["omega"]], [*final["v"], final["omega"]],
                               rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(rep.points()[1][0], final["point_v"], rtol=1e-7, atol=1e-9)


def test_a_recollision_needs_a_previous_hit_since_the_wall():
    """The recollision flag is cleared at a wall: the same point struck again after a wall
    contact is a fresh collision. Two encounters of one point, with a specular wall hit
    between them (the point is sent back by the wall): two collisions, no recollision."""
    from needlebath import Scene
    from needlebath.explicit_md import Replica

    rep = Replica(Scene(1.0, mass_ratio=1e-3, inertia=1.0, density=1 / 36), 6.0, "specular",
                  np.random.SeedSequence(0), 0.0, bath=False, n_points=1, far_bath="explicit")
    fs = rep.fs
    fs[_layout.S_X] = fs[_layout.S_Y] = 0.0
    fs[_layout.S_TH] = 0.0
    fs[_layout.S_TN] = fs[_layout.S_T]
    rep.point_tables.ints[0, :] = 0
    rep.point_tables.active_pos[:] = -1
    rep.point_tables.floats[0, _layout.PX], rep.point_tables.floats[0, _layout.PY] = 0.05, 2.5
    rep.point_tables.floats[0, _layout.PVX], rep.point_tables.floats[0, _layout.PVY] = 0.0, -1.0  # straight down onto the needle's face
    rep.point_tables.floats[0, _layout.PT] = fs[_layout.S_T]
    rep.acc[:] = 0.0
    rep.set_needle(0.0, 0.0, 0.0)
    rep.advance(2)
    assert rep.acc[_layout.A_COLL] == 2 and rep.acc[_layout.A_WALLS] >= 1
    assert rep.acc[_layout.A_RECOLL] == 0


def test_contact_rule_v_c_branch():
    """One contact through the kernel's _collide at set approach speeds gin (units of v_c):
    alpha gin >= v_c: plain restitution, a collision; alpha gin < v_c: raised to v_c, a hop
    when gin < 2 v_c, a collision otherwise (alpha < 1/2); alpha = 1: never raised. The
    outgoing normal speed is read off the velocities (side g' = -gout)."""
    vc = 0.01
    cases = [  # alpha, gin / v_c, expected gout / v_c, hop
        (0.5, 10.0, 5.0, False), (0.5, 2.5, 1.25, False), (0.5, 1.5, 1.0, True),
        (0.5, 0.2, 1.0, True), (0.3, 3.0, 1.0, False), (0.3, 1.9, 1.0, True),
        (1.0, 0.5, 0.5, False), (0.0, 5.0, 1.0, False), (0.0, 1.0, 1.0, True),
    ]
    from needlebath import Scene
    from needlebath.explicit_md import Replica

    for alpha, gin, gout, hop in cases:
        rep = Replica(Scene(alpha, mass_ratio=0.7, inertia=0.1, density=0.2), 5.0, "thermal",
                      np.random.SeedSequence(1), vc, bath=False, far_bath="explicit")
        lam, theta, side = 0.3, 0.4, -1
        n = np.array([-math.sin(theta), math.cos(theta)])
        u = np.array([math.cos(theta), math.sin(theta)])
        fs = rep.fs
        fs[_layout.S_X:_layout.S_Y + 1] = 0.0
        om = 0.2
        v1 = np.array([0.1, -0.05])
        # point velocity along n chosen so that side * g = gin * v_c
        g = side * gin * vc
        v2 = v1 + n * (lam * om - g) + 0.3 * u  # (v1 - v2).n + lam om = g
        fs[_layout.S_VX], fs[_layout.S_VY], fs[_layout.S_TH], fs[_layout.S_OM], fs[_layout.S_TN] = v1[0], v1[1], theta, om, 0.0
        rep.point_tables.floats[0, _layout.PX:_layout.PY + 1] = lam * u
        rep.point_tables.floats[0, _layout.PVX:_layout.PVY + 1] = v2
        rep.point_tables.floats[0, _layout.PT] = 0.0
        rep.point_tables.ints[0, _layout.SIDE] = side
        rep.point_tables.ints[0, _layout.HIT] = 0
        rep.point_tables.ints[0, _layout.CONT] = 0
        rep.acc[:] = 0.0
        g0 = (v1 - v2) @ n + lam * om
        assert side * g0 == pytest.approx(gin * vc, rel=1e-12)
        _events.collide(0, 0.0, fs, rep.fp, rep.acc, rep.point_tables.floats, rep.point_tables.ints)
        g1 = (np.array([fs[_layout.S_VX], fs[_layout.S_VY]]) - rep.point_tables.floats[0, _layout.PVX:_layout.PVY + 1]) @ n + lam * fs[_layout.S_OM]
        assert -side * g1 == pytest.approx(gout * vc, rel=1e-9), (alpha, gin)
        assert rep.acc[_layout.A_REG] == (1 if hop else 0) and rep.acc[_layout.A_COLL] == (0 if hop else 1), (alpha, gin)
        assert rep.point_tables.ints[0, _layout.CONT] == (1 if gout <= 1.0 else 0)  # sustained contact starts
