"""The exact sliding phase of a point on a turning needle (needlebath._contact, "Sliding
phase") and its use by the encounter operator (``collapse="slide"``).

The fast quadrature is held to a plain lab-frame integration of Newton's laws
(needlebath.reference.slide.slide, scipy DOP853) and to adaptive QUADPACK; conservation
laws are checked on the fast code's own end states. Statistical comparisons use fixed seeds
and |a - b| <= k sigma with k written next to them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from needlebath import InputError, Scene, dsmc
from needlebath import _contact as C
from needlebath.reference import slide as R
from needlebath.dsmc import encounter as E

HALF = 0.5


def _random_slides(rng, count):
    """Slide starts: m/M log-uniform in [0.2, 5], I in {1/12, 1/16, 0.3}, lam uniform on the
    needle, omega ~ N(0, 9), lam' ~ N(0, 1); the side is the one the force (S1) pushes on."""
    for _ in range(count):
        m = float(np.exp(rng.uniform(-1.6, 1.6)))
        inertia = float(rng.choice([1 / 12, 1 / 16, 0.3]))
        lam, om, lamdot = rng.uniform(-HALF, HALF), 3.0 * rng.normal(), rng.normal()
        side = 1.0 if lamdot * om > 0 else -1.0
        yield m, inertia, lam, lamdot, om, side, rng.uniform(0.0, 2.0 * math.pi), rng.normal(size=2)


def _lab(vc, m, lam, lamdot, om, th, x_needle=(0.0, 0.0)):
    vx, vy, ux, uy, px, py = C.slide_pair_state(vc[0], vc[1], m, lam, lamdot, om, th)
    x = np.asarray(x_needle, dtype=float)
    return x, np.array([vx, vy]), x + np.array([px, py]), np.array([ux, uy])


# --- the fast slide against the plain lab-frame reference --------------------------------

def test_slide_end_state_duration_turn_and_integrals_against_newton():
    """40 random slides: the end kind, duration, turn, angular velocity, lever arm and both
    bodies' lab velocities equal the DOP853 integration of the constrained Newton equations
    (rtol 1e-13) to 1e-10, and so do the time integrals of |v|^2, omega^2, (v.n)^2, (v.u)^2
    (relative to max(1, value)); both kinds of end occur."""
    rng = np.random.default_rng(21)
    kinds = {C.TIP_EXIT: 0, C.LIFT_OFF: 0}
    for m, inertia, lam, lamdot, om, side, th, vc in _random_slides(rng, 40):
        kind, T, lam1, ld1, om1, dth = C.slide_end(lam, lamdot, om, m, inertia, HALF)
        x1, v1, x2, v2 = _lab(vc, m, lam, lamdot, om, th, x_needle=rng.normal(size=2))
        ref = R.slide(x1, v1, th, om, x2, v2, side=side, m=m, inertia=inertia)
        assert kind == {"tip": C.TIP_EXIT, "lift-off": C.LIFT_OFF}[ref["kind"]]
        kinds[kind] += 1
        assert abs(T - ref["duration"]) < 1e-10
        assert abs(th + dth - ref["theta"]) < 1e-10 and abs(om1 - ref["omega"]) < 1e-10
        assert abs(lam1 - ref["lam"]) < 1e-10
        _, w1, _, w2 = _lab(vc, m, lam1, ld1, om1, th + dth)
        np.testing.assert_allclose(np.concatenate([w1, w2]), np.concatenate([ref["v_needle"], ref["v_point"]]),
                                   rtol=0, atol=1e-10)
        ints = C.slide_integrals(math.inf, lam, lamdot, om, th, vc[0], vc[1], m, inertia, HALF)
        for got, name in zip(ints, ("int_v2", "int_om2", "int_vn2", "int_vu2")):
            assert abs(got - ref[name]) < 1e-10 * max(1.0, abs(ref[name])), name
    assert kinds[C.TIP_EXIT] > 5 and kinds[C.LIFT_OFF] > 5, kinds


def test_state_and_integrals_inside_a_slide_against_newton():
    """At random times inside 25 slides, slide_state_at (lever arm, its rate, omega, turn)
    and slide_integrals cut at that time equal the reference's dense output to 1e-9."""
    rng = np.random.default_rng(22)
    for m, inertia, lam, lamdot, om, side, th, vc in _random_slides(rng, 25):
        T = C.slide_end(lam, lamdot, om, m, inertia, HALF)[1]
        x1, v1, x2, v2 = _lab(vc, m, lam, lamdot, om, th)
        sol = R.slide(x1, v1, th, om, x2, v2, side=side, m=m, inertia=inertia)["sol"]
        t = rng.uniform(0.0, T)
        y = sol.sol(t)
        u = np.array([math.cos(y[4]), math.sin(y[4])])
        r, rd = y[6:8] - y[0:2], y[8:10] - y[2:4]
        lam_t, ld_t, om_t, dth_t = C.slide_state_at(t, lam, lamdot, om, m, inertia, HALF)
        np.testing.assert_allclose([lam_t, ld_t, om_t, th + dth_t], [r @ u, rd @ u, y[5], y[4]], rtol=0, atol=1e-9)
        ints = C.slide_integrals(t, lam, lamdot, om, th, vc[0], vc[1], m, inertia, HALF)
        np.testing.assert_allclose(ints, y[10:14], rtol=1e-9, atol=1e-12)
    # the ends of the range: t <= 0 is the start, t >= duration the end
    m, inertia, lam, lamdot, om = 1.0, 1 / 12, 0.1, 0.7, 2.0
    end = C.slide_end(lam, lamdot, om, m, inertia, HALF)
    assert C.slide_state_at(-1.0, lam, lamdot, om, m, inertia, HALF) == (lam, lamdot, om, 0.0)
    assert C.slide_state_at(end[1] * 2, lam, lamdot, om, m, inertia, HALF) == end[2:]


def test_duration_and_turn_against_adaptive_quadrature():
    """(S3) by the composite Gauss-Legendre rule against QUADPACK on the same integrands, over
    2000 slides including nearly radial (lam' ~ 10) and nearly co-rotating (lam' ~ 1e-3)
    starts: relative error < 1e-14 (the rule is exact to roundoff)."""
    rng = np.random.default_rng(23)
    worst = 0.0
    for _ in range(2000):
        m = float(np.exp(rng.uniform(-2, 2)))
        inertia = float(rng.choice([1 / 12, 1 / 16, 0.3, 0.01]))
        lam, om = rng.uniform(-HALF, HALF), 3.0 * rng.normal()
        lamdot = rng.normal() * float(rng.choice([1.0, 1e-3, 10.0]))
        kind, T, lam1, _, _, dth = C.slide_end(lam, lamdot, om, m, inertia, HALF)
        mu = m / (1 + m)
        _, a, sinh_form, s0, direction, length, l, two_e, _ = C._orbit(lam, lamdot, om, mu, inertia, HALF)

        def j(x):
            s = s0 + direction * x
            y = a * (math.sinh(s) if sinh_form else math.cosh(s))
            return inertia + mu * y * y
        tq = quad(lambda x: math.sqrt(j(x) / two_e), 0, length, epsabs=0, epsrel=1e-13, limit=200)[0]
        thq = quad(lambda x: l / math.sqrt(two_e * j(x)), 0, length, epsabs=0, epsrel=1e-13, limit=200)[0]
        if tq > 0:
            worst = max(worst, abs(T - tq) / tq, abs(dth - thq) / abs(thq))
    assert worst < 1e-14, worst


# --- physics of the slide ------------------------------------------------------------------

def test_slide_conserves_momentum_angular_momentum_and_energy():
    """Through slide_end, the lab-frame momentum M v + m u, the angular momentum about a fixed
    lab point (X x M v + Y x m u + I omega, positions moved with the uniform centre of mass)
    and the energy M v^2/2 + m u^2/2 + I omega^2/2 hold to 1e-13 (relative), over 3000
    random slides with m/M from 0.2 to 5."""
    rng = np.random.default_rng(24)
    worst = {"p": 0.0, "l": 0.0, "e": 0.0}
    for m, inertia, lam, lamdot, om, side, th, vc in _random_slides(rng, 3000):
        kind, T, lam1, ld1, om1, dth = C.slide_end(lam, lamdot, om, m, inertia, HALF)
        xc0 = rng.normal(size=2)                         # the centre of mass at the start
        c = m / (1 + m)

        def state(lam_, ld_, om_, th_, xc):
            vx, vy, ux, uy, px, py = C.slide_pair_state(vc[0], vc[1], m, lam_, ld_, om_, th_)
            x = xc - c * np.array([px, py])              # needle centre; the point at x + p
            y = x + np.array([px, py])
            v, u = np.array([vx, vy]), np.array([ux, uy])
            p = v + m * u
            ang = (x[0] * v[1] - x[1] * v[0]) + m * (y[0] * u[1] - y[1] * u[0]) + inertia * om_
            e = 0.5 * (v @ v) + 0.5 * m * (u @ u) + 0.5 * inertia * om_ ** 2
            return p, ang, e
        p0, l0, e0 = state(lam, lamdot, om, th, xc0)
        p1, l1, e1 = state(lam1, ld1, om1, th + dth, xc0 + vc * T)
        scale = 1.0 + abs(e0)
        worst["p"] = max(worst["p"], float(np.max(np.abs(p1 - p0))) / (1.0 + np.max(np.abs(p0))))
        worst["l"] = max(worst["l"], abs(l1 - l0) / (1.0 + abs(l0)))
        worst["e"] = max(worst["e"], abs(e1 - e0) / scale)
    assert max(worst.values()) < 1e-13, worst


def test_lift_off_where_the_force_changes_sign_and_tip_exits_move_out():
    """A lift-off ends where the force (S1) ~ lam' omega changes sign: lam' = 0 there, the
    force pushes (side * N > 0) just before (slide_state_at at 99.9 % of the duration), and
    the free flight afterwards leaves the face (side * d > 0 until release_time and on a
    fine grid up to it). A tip exit ends at |lam| = L/2 moving outwards (lam lam' > 0), at
    the rim of the disk, so the point leaves with no later contact."""
    rng = np.random.default_rng(25)
    seen = {C.TIP_EXIT: 0, C.LIFT_OFF: 0}
    for m, inertia, lam, lamdot, om, side, th, vc in _random_slides(rng, 400):
        kind, T, lam1, ld1, om1, dth = C.slide_end(lam, lamdot, om, m, inertia, HALF)
        seen[kind] += 1
        mu = m / (1 + m)
        lt, ldt, omt, _ = C.slide_state_at(0.999 * T, lam, lamdot, om, m, inertia, HALF)
        force = 2 * mu * inertia * ldt * omt / (inertia + mu * lt * lt)
        assert side * force > 0, (lam, lamdot, om)
        if kind == C.TIP_EXIT:
            assert abs(lam1) == HALF and lam1 * ld1 > 0
            continue
        assert ld1 == 0.0 and abs(lam1) < abs(lam) and lam1 * lam > 0
        t0 = C.release_time(lam1, 0.0, om1, side)
        assert 0 < t0 < math.inf
        _check_clear_until(lam1, 0.0, om1, side, t0)
    assert seen[C.TIP_EXIT] > 50 and seen[C.LIFT_OFF] > 50, seen


def _check_clear_until(lam, lamdot, om, side, t0):
    """side * d(t) > 0 on (0, t0] for the free flight from a release at lam (plain formula:
    r(t) = lam u0 + (lam' u0 + lam omega n0) t against the rotating normal)."""
    t = np.linspace(0.0, t0, 2001)[1:]
    x = om * t
    d = (lam + lamdot * t) * (-np.sin(x)) + lam * om * t * np.cos(x)
    assert np.all(side * d > 0), (lam, lamdot, om, side, float(np.min(side * d)))


def test_release_time_leaves_the_face_clear():
    """After a release (zero normal relative velocity, the face not pushing: side lam' omega
    <= 0), the point is clear of the face up to release_time: 2000 random releases. A needle
    that does not turn never meets the point again (inf); a pushing face gives 0."""
    rng = np.random.default_rng(26)
    for _ in range(2000):
        lam, om, lamdot = rng.uniform(-HALF, HALF), 3.0 * rng.normal(), rng.normal()
        side = -1.0 if lamdot * om > 0 else 1.0
        t0 = C.release_time(lam, lamdot, om, side)
        assert t0 > 0
        _check_clear_until(lam, lamdot, om, side, t0)
    assert C.release_time(0.2, 0.5, 0.0, 1.0) == math.inf
    assert C.release_time(0.2, 0.5, 1.0, 1.0) == 0.0


def test_slide_contact_outcomes():
    """The rule of the exact model: alpha = 0 leaves zero normal relative velocity and slides
    when the force pushes, is released otherwise; 0 < alpha < 1 bounces at alpha g_in above
    v_s, and below it slides when the force pushes, bounces at alpha g_in when it does not;
    alpha = 1 never slides. The normal relative velocity after the impulse is -side gout."""
    m, inertia, lam, vs = 1.0, 1 / 12, 0.3, 1e-3
    k = 1.0 / m + 1.0 + lam * lam / inertia

    def after(g, side, lamdot, om, alpha):
        J, gout, outcome, _ = C.slide_contact(g, side, lam, lamdot, om, alpha, vs, m, inertia)
        # the normal relative velocity after the impulse, written out: g + J k
        return g + J * k, gout, outcome
    # a point on side +1 approaches when g > 0; lam' omega > 0 pushes on side +1
    for alpha, g, lamdot, want, gout in [
            (0.0, 0.5, 1.0, C.SLIDE, 0.0), (0.0, 0.5, -1.0, C.RELEASE, 0.0),
            (0.5, 0.5, 1.0, C.BOUNCE, 0.25), (0.5, 1.5e-3, 1.0, C.SLIDE, 0.0),
            (0.5, 1.5e-3, -1.0, C.BOUNCE, 0.75e-3), (1.0, 1e-5, 1.0, C.BOUNCE, 1e-5)]:
        for side in (1.0, -1.0):  # the other side: g and lam' mirrored
            g_after, got_out, outcome = after(side * g, side, side * lamdot, 2.0, alpha)
            assert outcome == want and got_out == pytest.approx(gout, rel=1e-12, abs=0)
            assert g_after == pytest.approx(-side * gout, abs=1e-15)


# --- the encounter operator with the sliding phase ------------------------------------------

def _random_encounters(rng, count):
    for _ in range(count):
        yield rng.normal(size=2), math.sqrt(12.0) * rng.normal(), rng.normal(size=2), rng.uniform(-0.5, 0.5), \
            rng.uniform(0.0, 2.0 * math.pi)


@pytest.mark.parametrize("alpha, vs", [(0.0, 1e-3), (0.3, 1e-2)])
def test_encounter_with_slides_against_the_plain_reference(alpha, vs):
    """Same entries: the kernel's contacts, slides and outgoing velocities equal those of the
    plain reference (grid-scan contact search, the rule written out, DOP853 slides) to 1e-8.
    The cases: the first 12 random entries whose encounter (by the kernel) has a slide
    ending in a lift-off, 8 with a tip exit and 8 with no slide."""
    rng = np.random.default_rng(27)
    want = {"lift-off": 12, "tip": 8, "none": 8}
    cases = []
    for v, om, u, b, th in _random_encounters(rng, 20000):
        tal = E.new_tally()
        out = E.encounter(v[0], v[1], om, u[0], u[1], b, th, 1.0, 1 / 12, alpha, 0.0, 10**5, tal,
                          E.COLLAPSE_SLIDE, vs)
        key = "lift-off" if tal[E.X_LIFT_OFFS] else "tip" if tal[E.X_TIP_EXITS] else "none"
        if out[5] > 0 and want[key] > 0:
            want[key] -= 1
            cases.append((v, om, u, b, th, out, tal))
    assert not any(want.values()), want
    for v, om, u, b, th, out, tal in cases:
        rv, rom, ru, events = R.encounter(v, om, u, b, th, restitution=alpha, snap_speed=vs, m=1.0, inertia=1 / 12)
        kinds = [e[0] for e in events]
        assert out[5] == kinds.count("contact") and tal[E.X_SLIDES] == kinds.count("slide")
        assert tal[E.X_LIFT_OFFS] == sum(1 for e in events if e[0] == "slide" and e[2] == "lift-off")
        assert tal[E.X_HOPS] == 0 and tal[E.X_COLL] == out[5]
        np.testing.assert_allclose(out[:5], [rv[0], rv[1], rom, ru[0], ru[1]], rtol=0, atol=1e-8)


def test_hops_converge_to_the_slide_encounter_by_encounter_linearly_in_v_c():
    """alpha = 0, M = m, 4000 entries with thermal-like needle states (v ~ N(0, 0.4), omega ~
    N(0, 3.24) per component): the hop regularisation's outgoing needle velocities
    approach the sliding phase's on the same entries, the median |difference| shrinking
    in proportion to v_c (ratio 4 from v_c = 0.01 to 0.0025: measured 4.0; a sqrt(v_c)
    bias would give 2), below 2 v_c, with < 1 % of the encounters apart by more than 0.01 at
    v_c = 0.0025 (those whose contact sequence the hops change)."""
    rng = np.random.default_rng(29)
    cases = [(rng.normal(size=2) * math.sqrt(0.4), rng.normal() * 1.8, rng.normal(size=2), rng.uniform(-0.5, 0.5),
              rng.uniform(0.0, 2.0 * math.pi)) for _ in range(4000)]

    def outcomes(collapse, vc, vs):
        out = np.zeros((len(cases), 4))
        for i, (v, om, u, b, th) in enumerate(cases):
            o = E.encounter(v[0], v[1], om, u[0], u[1], b, th, 1.0, 1 / 12, 0.0, vc, 10**6, E.new_tally(),
                            collapse, vs)
            out[i] = o[0], o[1], o[2], o[5]
        return out
    slide = outcomes(E.COLLAPSE_SLIDE, 0.0, 1e-3)
    hit = slide[:, 3] > 0
    med = {}
    for vc in (1e-2, 2.5e-3):
        d = np.abs(outcomes(E.COLLAPSE_HOPS, vc, 0.0)[:, :3] - slide[:, :3]).max(axis=1)[hit]
        med[vc] = float(np.median(d))
        assert med[vc] < 2 * vc, (vc, med[vc])
    assert (d > 1e-2).mean() < 0.01
    assert 3.0 < med[1e-2] / med[2.5e-3] < 5.0, med
    assert hit.sum() > 2000


def test_one_implementation_of_the_slide():
    assert E.slide_end is C.slide_end and E.slide_contact is C.slide_contact and E.release_time is C.release_time


def test_encounter_with_slides_conserves_momentum_and_dissipates():
    """alpha = 0 and 0.4, m/M = 1 and 5: every encounter conserves M v + m u to roundoff and
    never gains energy; a needle that cannot turn (I = inf, omega = 0) has at most one
    contact and no slide, at alpha = 0 too (the point leaves along the axis)."""
    rng = np.random.default_rng(28)
    worst_p = 0.0
    slides = 0
    for alpha in (0.0, 0.4):
        for m, inertia in ((1.0, 1 / 12), (5.0, 1 / 16)):
            for v, om, u, b, th in _random_encounters(rng, 1500):
                tal = E.new_tally()
                vx, vy, om2, ux, uy, n, _, _ = E.encounter(v[0], v[1], om, u[0], u[1], b, th, m, inertia, alpha,
                                                           0.0, 10**5, tal, E.COLLAPSE_SLIDE, 1e-3)
                e0 = 0.5 * (v @ v) + 0.5 * inertia * om ** 2 + 0.5 * m * (u @ u)
                e1 = 0.5 * (vx * vx + vy * vy) + 0.5 * inertia * om2 ** 2 + 0.5 * m * (ux * ux + uy * uy)
                assert e1 <= e0 * (1 + 1e-13)
                p0 = v + m * u
                worst_p = max(worst_p, abs(vx + m * ux - p0[0]), abs(vy + m * uy - p0[1]))
                slides += tal[E.X_SLIDES]
                assert tal[E.X_CAPPED] == 0 and tal[E.X_ANOM] == 0
    assert worst_p < 1e-12 and slides > 500
    tal = E.new_tally()
    for v, _, u, b, th in _random_encounters(rng, 2000):
        out = E.encounter(v[0], v[1], 0.0, u[0], u[1], b, th, 1.0, math.inf, 0.0, 0.0, 10**5, tal,
                          E.COLLAPSE_SLIDE, 1e-3)
        assert out[5] <= 1 and out[2] == 0.0
    assert tal[E.X_SLIDES] == 0 and tal[E.X_RECOLL] == 0 and tal[E.X_RELEASES] == tal[E.X_CONTACTS] > 1000


# --- operator level ------------------------------------------------------------------------

#: The hop regularisation's v_c -> 0 limit at alpha = 0 (M = m, I = 1/12): encounter DSMC with
#: collapse="hops", replicas = 8, at v_c = 0.01 (seed 7, 4e6 and seed 8, 4e7 collisions),
#: 0.0025 (seed 7, 4e6 and seed 8, 3.2e7) and 0.000625 (seed 7, 4e6 and seed 8, 8e6), fitted
#: linearly in v_c (the law of the encounter-by-encounter convergence above; chi2 0.2 and 1.0
#: on 1 degree of freedom): (value, error).
HOP_LIMIT_ALPHA0 = {"gamma_T": (0.40191, 0.00015), "gamma_R": (0.27178, 0.00013)}


def test_exact_slide_agrees_with_the_hop_limit_at_alpha_0():
    """alpha = 0, 2e6 collisions (about 3 CPU s): the sliding phase's gamma_T, gamma_R agree
    within k = 4 combined error bars (about 0.6 %) with the hop regularisation's v_c -> 0
    limit, stored above, while the default v_c = 0.01 alone is off by 0.3 % in gamma_R."""
    r = dsmc.run(Scene(0.0), 2 * 10**6, replicas=8, seed=41, operator="encounter", workers=2)
    assert r.collapse == "slide" and r.hops_per_collision.value == 0.0 and r.slides_per_collision.value > 0.3
    assert r.capped_encounters == 0 and r.diagnostics["anomalies"] == 0
    for q, (limit, limit_err) in HOP_LIMIT_ALPHA0.items():
        est = getattr(r, q)
        err = math.hypot(est.error, limit_err)
        assert err < 1e-3
        assert abs(est.value - limit) <= 4 * err, (q, est.value, limit, err)   # k = 4


@pytest.mark.slow
def test_slow_slide_against_hops_side_by_side_at_alpha_0():
    """alpha = 0, 4e7 collisions of each model (about 10 CPU minutes, the hops' share): hops at
    v_c = 0.01 sit above the sliding phase by their bias, measured +0.0009 in gamma_R
    (0.27298(16) pooled over seeds 7 and 8 against 0.27209(4)) and +0.0005 in gamma_T
    (0.40226(11) against 0.40175(5)): each difference is positive by more than 2 combined
    error bars and within k = 4 of the measured one."""
    kw = dict(replicas=8, seed=42, operator="encounter", workers=2)
    hop = dsmc.run(Scene(0.0), 4 * 10**7, collapse="hops", **kw)
    sl = dsmc.run(Scene(0.0), 4 * 10**7, **kw)
    for q, measured in (("gamma_R", 0.0009), ("gamma_T", 0.0005)):
        a, b = getattr(hop, q), getattr(sl, q)
        diff, err = a.value - b.value, math.hypot(a.error, b.error)
        assert diff > 2 * err and abs(diff - measured) <= 4 * err, (q, diff, err)   # k = 4


@pytest.mark.parametrize("kwargs, match", [
    (dict(operator="encounter", collapse="sticky"), "collapse must be one of"),
    (dict(operator="encounter", collapse="slide", collapse_speed=0.01), "collapse_speed is the hop floor"),
    (dict(operator="encounter", collapse="hops", snap_speed=0.01), "snap_speed belongs"),
    (dict(operator="encounter", snap_speed=0.0), "snap_speed must be > 0"),
    (dict(operator="encounter", snap_speed=-1.0), "snap_speed"),
    (dict(collapse="slide"), "operator='encounter' only"),
    (dict(snap_speed=0.01), "operator='encounter' only"),
])
def test_bad_collapse_options_are_refused_in_one_line(kwargs, match):
    for call in (lambda: dsmc.run(Scene(0.5), 1000, **kwargs),
                 lambda: dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 1.0], replicas=2, **kwargs)):
        with pytest.raises(InputError, match=match) as info:
            call()
        assert "\n" not in str(info.value)


def test_collapse_model_defaults_and_records():
    """No collapse option: the sliding phase; collapse_speed alone: the hops at that v_c (its
    meaning before the sliding phase existed); both recorded in provenance and to_dict."""
    a = dsmc.run(Scene(0.3), 5000, replicas=2, seed=1, operator="encounter")
    b = dsmc.run(Scene(0.3), 5000, replicas=2, seed=1, operator="encounter", collapse_speed=0.02)
    assert (a.collapse, a.snap_speed, a.collapse_speed) == ("slide", C.DEFAULT_SNAP_SPEED, 0.0)
    assert (b.collapse, b.snap_speed, b.collapse_speed) == ("hops", 0.0, 0.02)
    assert dict(b.provenance.parameters)["collapse"] == "hops" and b.slides_per_collision.value == 0.0
    for name in ("slides", "tip_exits", "lift_offs", "releases", "slide_time"):
        assert name in a.to_dict()["diagnostics"] and name not in b.diagnostics
    assert a.diagnostics["slides"] == a.diagnostics["tip_exits"] + a.diagnostics["lift_offs"] > 0
    rel = dsmc.relax(Scene(0.3), 1.0, 1.0, [0.0, 1.0], replicas=4, seed=1, operator="encounter")
    assert dict(rel.provenance.parameters)["collapse"] == "slide"
