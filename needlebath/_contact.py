"""The needle-point contact, shared by the explicit MD and the encounter operator (numba).

One implementation of each piece that a two-body needle-point motion needs (docs/physics.md,
"Collision rule" and "Explicit event-driven MD"); :mod:`needlebath.explicit_md._events`
and :mod:`needlebath.dsmc.encounter` both import them, so the MD at vanishing density and
the dilute-limit encounter operator follow the same motion, contact by contact.

Geometry. Relative to the needle centre a point is at r(t) = p + dv t (dv = point velocity
minus needle velocity); the axis is u = (cos th, sin th), the normal n = (-sin th, cos th),
th(t) = th0 + omega t. The signed distance d = r.n has d' = dv.n - omega lam and
d'' = -2 omega dv.u - omega^2 d, lam = r.u. A contact needs |r| <= L/2 (the disk swept by
the needle, of which the needle is a diameter), and inside that disk every root of d lies
on the segment; a point inside the disk cannot change side without a contact.

* :func:`first_contact`: Frenkel-Maguire bounded stepping to the first root of side * d.
* :func:`entry_side`: the side a point is on as it enters the disk (read once, there).
* :func:`chord_exit`: when a point inside the disk leaves it along its straight line.
* :func:`contact_lever`: the contact's lever arm lam on the segment (and a geometry check).
* :func:`contact_impulse`: the collision rule J = (g' - g)/(1/m + 1/M + lam^2/I) with the
  collapse regularisation v_c (the pair never separates slower than v_c when alpha < 1),
  which also says whether the contact is a *hop* of a sustained contact.
* The exact alternative to that regularisation, the *sliding phase* (below):
  :func:`slide_contact` (the collision rule with the snap speed v_s, and whether the contact
  starts a slide), :func:`slide_end`, :func:`slide_state_at`, :func:`slide_integrals`,
  :func:`slide_pair_state` and :func:`release_time`.

Sliding phase (docs/physics.md, "Inelastic collapse"). A point on the leading face of a turning
needle is pushed back by the face like a ball bouncing under gravity; for alpha < 1 its
bounces accumulate geometrically and the pair goes on in sustained frictionless contact:
the point slides along the turning needle. In the two-body centre-of-mass frame (the centre
of mass moves uniformly throughout), with mu = m M/(m + M) and the point at signed lever
lam on the axis u, r = lam u, r' = lam' u + lam omega n, and the Lagrangian is

    Lag = mu (lam'^2 + lam^2 omega^2)/2 + I omega^2/2.

Its conserved quantities are the angular momentum and the energy

    l = (I + mu lam^2) omega = J(lam) omega,          J(lam) = I + mu lam^2,
    E = mu lam'^2/2 + l^2/(2 J(lam)),

and its radial equation is lam'' = lam omega^2. The constraint force N n on the point (-N n
on the needle at lam u) follows from Newton's laws: r'' = N n/mu, whose n component is
2 lam' omega + lam omega' = N/mu, and I omega' = -N lam (the torque of -N n at lam u), so

    N = 2 mu I lam' omega / (I + mu lam^2).                                        (S1)

It pushes the point away from the face it is on (side s: s d > 0 off the needle) when
s N > 0, i.e. s lam' omega > 0. omega never changes sign (l is conserved), so the slide
ends when lam' = 0 (*lift-off*: N changes sign there, and the pair parts with zero normal
relative velocity) or when the point reaches a tip, |lam| = L/2 (*tip exit*; it then moves
outwards from the disk |r| <= L/2 and has no later contact).

Orbit. lam'^2 = (2E - l^2/J)/mu = 2E (lam^2 - kappa^2)/J(lam), with

    kappa^2 = (l^2 - 2 E I)/(2 E mu) = (J0 lam0^2 omega0^2 - I lam0'^2)/(2E)             (S2)

(the second form, from the initial state (lam0, lam0', omega0), J0 = J(lam0), has no
cancellation). The effective potential
l^2/(2J) is a hill at lam = 0: a point moving outwards (lam lam' > 0) reaches the tip; one
moving inwards turns at |lam| = kappa (lift-off) when kappa^2 > 0, and crosses lam = 0 to the
opposite tip when kappa^2 < 0. The turning point makes t = int dlam/|lam'| singular like
1/sqrt(lam - kappa); the change of variable that removes it is

    lam = kappa cosh(s)   (kappa^2 > 0),      lam = q sinh(s), q^2 = -kappa^2   (kappa^2 < 0),

for which dlam/sqrt(lam^2 - kappa^2) = ds, so that

    t = int sqrt(J/(2E)) ds,     theta - theta0 = int omega dt = l int ds/sqrt(2 E J),  (S3)

with smooth integrands (analytic in the strip |Im s| < pi/2: J(lam(s)) vanishes only
on |Im s| = pi/2, for the sinh form because I/(mu q^2) = 2EI/(2EI - l^2) > 1).
The start is s0 = asinh(|lam0'| sqrt(J0/(2E))/kappa) (the accurate form near a turning
point) or asinh(lam0/q); the end is 0 (lift-off), acosh((L/2)/kappa) or
asinh(+-(L/2)/q) (tip). Composite Gauss-Legendre quadrature in s (panels of width
SLIDE_PANEL, SLIDE_NODES nodes each) converges geometrically: the strip puts a panel of
width 1 inside a Bernstein ellipse of rho = 6.4, an error ~ rho^-20 ~ 1e-16 relative with
10 nodes, so the quadrature, not an ODE integration, is both exact to roundoff and cheap
(tens of square roots). At the end, lift-off: lam = sign(lam0) kappa,
lam' = 0; tip exit: lam = +-L/2, lam' = sign(lam0') sqrt(2E (L^2/4 - kappa^2)/J); in both,
omega = l/J(lam), so l and E hold to roundoff. Lab-frame velocities and positions follow
from the centre of mass (:func:`slide_pair_state`): with c = m/(M + m), the needle centre
moves at V - c r' and the point at V + (1 - c) r'.

Entering a slide (:func:`slide_contact`). A contact with approach speed g_in leaves the
pair separating at alpha g_in. At alpha = 0 that is zero; for 0 < alpha < 1 the bounces
of a collapse shrink geometrically and the contact is *snapped* to zero separation speed
when alpha g_in <= v_s, the snap speed (alpha = 1 is never snapped). A contact that leaves
zero normal relative velocity starts a slide when the constraint force (S1) then pushes
(s lam' omega > 0). When it would pull, the face falls away from the point of itself: at
alpha = 0 the pair is *released* with zero normal relative velocity (no slide) and the
first-contact search restarts after :func:`release_time`; a snapped contact with alpha > 0
bounces at alpha g_in instead. Snapping drops the tail of a bounce sequence, of duration
~ 2 v_s/(a (1 - alpha)) for a normal acceleration a, and dissipates at once the normal
kinetic energy (~ v_s^2) that the tail would have dissipated; what it changes vanishes
with v_s.

Reduced units M = L = 1 (the impulse's 1/M is written 1.0).
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._numba import jit

__all__ = ["first_contact", "entry_side", "chord_exit", "contact_lever", "contact_impulse",
           "slide_contact", "slide_end", "slide_state_at", "slide_integrals", "slide_pair_state",
           "release_time", "default_collapse_speed", "MAXIT", "CONTACT_EPS", "DEFAULT_COLLAPSE_SPEED",
           "COLLAPSE_ALPHA", "SMALL_COLLAPSE_FACTOR", "COLLAPSE_SPEED_RULE", "DEFAULT_SNAP_SPEED",
           "BOUNCE", "SLIDE", "RELEASE", "TIP_EXIT", "LIFT_OFF"]

#: Collapse speed v_c of the regularisation of inelastic collapse at alpha >= COLLAPSE_ALPHA
#: and m <= M, units of sqrt(T/M): no contact leaves the pair separating slower than v_c
#: when alpha < 1 (the default elsewhere: :func:`default_collapse_speed`).
DEFAULT_COLLAPSE_SPEED = 1e-2
#: Restitution below which the default collapse speed is reduced by SMALL_COLLAPSE_FACTOR.
COLLAPSE_ALPHA = 0.02
#: Factor of the default collapse speed below COLLAPSE_ALPHA.
SMALL_COLLAPSE_FACTOR = 0.15
#: The rule of :func:`default_collapse_speed` in words (the command-line help).
COLLAPSE_SPEED_RULE = (f"{DEFAULT_COLLAPSE_SPEED:g} min(1, sqrt(M/m)), times {SMALL_COLLAPSE_FACTOR:g} "
                       f"when alpha < {COLLAPSE_ALPHA:g}")
#: Default snap speed v_s of the exact collapse model, units of sqrt(T/M): for 0 < alpha < 1
#: a contact leaving the pair separating at alpha g_in <= v_s is snapped to zero separation
#: and, when the face pushes, starts a slide (see the module docstring).
DEFAULT_SNAP_SPEED = 1e-3

#: Outcomes of :func:`slide_contact`: the pair separates at alpha g_in (BOUNCE), slides
#: (SLIDE), or parts with zero normal relative velocity, the face not pushing (RELEASE).
BOUNCE = 0
SLIDE = 1
RELEASE = 2
#: Ends of a slide (:func:`slide_end`): the point reaches a tip, or the force changes sign.
TIP_EXIT = 1
LIFT_OFF = 2
#: Gauss-Legendre quadrature of the sliding phase: panels of width SLIDE_PANEL in the
#: variable s of (S3), SLIDE_NODES nodes each.
SLIDE_PANEL = 1.0
SLIDE_NODES = 10
_GL_X, _GL_W = np.polynomial.legendre.leggauss(SLIDE_NODES)
#: kappa^2 of an orbit exactly on the separatrix (kappa^2 = 0), relative to lam0^2: the
#: point then approaches lam = 0 in infinite time; it is given this tiny turning point.
_SEPARATRIX = 1e-300

#: Frenkel-Maguire steps before a search is suspended (the caller resumes it from there).
MAXIT = 20000
#: |side * d| below which a point moving away is taken to sit on the root just processed.
CONTACT_EPS = 1e-12
#: A contact whose lever arm or distance is off the segment by more than this is an anomaly.
GEOMETRY_TOL = 1e-9
#: Separation speed given to an exactly tangential elastic contact (g = 0), so the search
#: steps off it.
TANGENT_PUSH = 1e-15

_jit = jit(error_model="python")


def default_collapse_speed(alpha: float, mass_ratio: float = 1.0) -> float:
    """Default collapse speed v_c of the hop regularisation, units of sqrt(T/M).

    v_c = DEFAULT_COLLAPSE_SPEED * min(1, sqrt(M/m)), times SMALL_COLLAPSE_FACTOR when
    alpha < COLLAPSE_ALPHA (alpha the restitution, ``mass_ratio`` = m/M).

    Hops leave a sustained contact at v_c where the exact sliding phase leaves it at zero
    normal speed, which heats the needle. The bias of gamma_T and gamma_R is v_c times a
    function of v_c/alpha (only contacts slower than v_c/alpha are raised), largest at
    alpha = 0, where it is linear in v_c and scales roughly with v_c over the bath point's
    thermal speed sqrt(T/m). The rule keeps it below 0.1 % for every alpha and m/M
    measured (README, ``explicit_md``); each factor of v_c costs as much in hops, whose
    number grows like 1/v_c.
    """
    vc = DEFAULT_COLLAPSE_SPEED * min(1.0, 1.0 / math.sqrt(mass_ratio))
    return vc * SMALL_COLLAPSE_FACTOR if alpha < COLLAPSE_ALPHA else vc


@_jit
def first_contact(px, py, dvx, dvy, th, om, side, t0, t1, half, eps):
    """First root of f(t) = side * d(t) in [t0, t1] with f decreasing through it.

    Frenkel-Maguire bounded-curvature stepping: in the disk |r| <= half, |d''| <= D2 =
    2 |omega| |dv| + omega^2 half, so f(t + h) >= f + f' h - D2 h^2 / 2 and the positive
    root h of that parabola is a step that cannot jump over a root. A point at f <= eps
    that is moving away (f' >= 0) is treated as sitting on the root just processed and
    steps off it. Returns (t, status): status 1 contact at t, 0 none in [t0, t1],
    2 suspended after MAXIT steps (no contact before t; search again from there).
    """
    D2 = 2.0 * abs(om) * math.sqrt(dvx * dvx + dvy * dvy) + om * om * half
    t = t0
    for _ in range(MAXIT):
        if t > t1:
            return t1, 0
        a = th + om * t
        sn = math.sin(a)
        cs = math.cos(a)
        rx = px + dvx * t
        ry = py + dvy * t
        d = ry * cs - rx * sn
        lam = rx * cs + ry * sn
        dp = (dvy * cs - dvx * sn) - om * lam
        f = side * d
        fp = side * dp
        if f <= eps:
            if fp < 0.0:
                return t, 1
            f = 0.0
        if D2 > 0.0:
            disc = math.sqrt(fp * fp + 2.0 * D2 * f)
            if fp < 0.0:
                h = 2.0 * f / (disc - fp)
            else:
                h = (fp + disc) / D2
        else:
            if fp < 0.0:
                h = f / (-fp)
            else:
                return t1, 0
        if h < 1e-15:
            h = 1e-15
        t += h
    return t, 2


@_jit
def entry_side(dx, dy, dvx, dvy, cs, sn, om):
    """Side (+1: d > 0, -1: d < 0) of the needle a point enters the disk on.

    (dx, dy): the point relative to the needle centre, (dvx, dvy) its relative velocity,
    (cs, sn) = (cos th, sin th). The side is read once, at entry: a point cannot change
    side inside the disk without a collision, and reading sign(d) after a contact would
    see roundoff of either sign. A point entering on the needle's line (|d| <= 1e-12) is
    given the side it is about to move to.
    """
    d = dy * cs - dx * sn
    if abs(d) > 1e-12:
        return 1 if d > 0.0 else -1
    lam = dx * cs + dy * sn
    dp = (dvy * cs - dvx * sn) - om * lam
    return -1 if dp > 0.0 else 1


@_jit
def chord_exit(A, b, cd):
    """Time for a point inside the disk to leave it along its straight relative line.

    A = |dv|^2, b = p.dv, cd = |p|^2 - half^2 (p the point relative to the centre).
    Returns inf when the point is at rest relative to the centre, 0 when it is on or
    beyond the rim moving out.
    """
    if A == 0.0:
        return math.inf
    disc = b * b - A * cd
    if disc <= 0.0:
        return 0.0
    t2 = (-b + math.sqrt(disc)) / A
    if t2 < 0.0:
        t2 = 0.0
    return t2


@_jit
def contact_lever(rx, ry, cs, sn, half):
    """Lever arm lam = r.u of a contact, clamped to the segment, and whether the contact
    is off the segment by more than GEOMETRY_TOL (an anomaly: the tests assert none)."""
    lam = rx * cs + ry * sn
    anomalous = abs(ry * cs - rx * sn) > GEOMETRY_TOL or abs(lam) > half + GEOMETRY_TOL
    if lam > half:
        lam = half
    elif lam < -half:
        lam = -half
    return lam, anomalous


@_jit
def contact_impulse(g, side, lam, alpha, vc, m, inertia):
    """Normal impulse of one needle-point contact (docs/physics.md "Collision rule", paper eq 7).

    Parameters
    ----------
    g : float
        Relative normal velocity (v_needle - v_point).n + lam omega of the contact.
    side : float
        +1 or -1, the side of the needle the point is on (its approach speed is side * g).
    lam : float
        Lever arm, L units, |lam| <= L/2.
    alpha, vc : float
        Restitution and collapse speed v_c (velocity units).
    m, inertia : float
        Point mass m/M and needle inertia I/(M L^2).

    Returns
    -------
    (J, gout, hop, not_approaching)
        The impulse J on the needle along n (minus J on the point): v += J n / M,
        omega += lam J / I, v_point -= J n / m. gout >= 0 is the separation speed:
        alpha * side g, raised to v_c when alpha < 1 and it would be slower (the
        regularisation of inelastic collapse: the geometric bouncing on the leading face
        of a turning needle ends in elastic hops of normal speed v_c, which converge to
        frictionless sliding as v_c -> 0); alpha = 1 is never regularised (energy is
        conserved to roundoff), except TANGENT_PUSH off an exactly tangential contact.
        ``hop``: the contact was raised to v_c and arrived slower than 2 v_c, a hop of a
        sustained contact (counted apart from collisions; for alpha < 1/2 a fast contact
        raised to v_c is still a collision). ``not_approaching``: the contact was
        reported at the roundoff level with side * g <= 0 and is processed with zero
        approach speed.
    """
    gin = side * g
    not_approaching = gin <= 0.0
    if not_approaching:
        gin = 0.0
    gout = alpha * gin
    raised = gout < vc and alpha < 1.0
    if raised:
        gout = vc
    elif gout == 0.0:
        gout = TANGENT_PUSH
    hop = raised and gin < 2.0 * vc
    # target g' = -side * gout: the rule with alpha_eff = gout / gin >= alpha
    J = (-side * gout - g) / (1.0 / m + 1.0 + lam * lam / inertia)
    return J, gout, hop, not_approaching


@_jit
def slide_contact(g, side, lam, lamdot, om, alpha, vs, m, inertia):
    """Normal impulse of one contact in the exact collapse model, and what follows it.

    Parameters
    ----------
    g, side, lam : float
        As in :func:`contact_impulse`: relative normal velocity of the contact, the
        point's side (+1/-1), lever arm (L units).
    lamdot : float
        lam' = (u_point - v_needle).u, the point's velocity along the axis relative to the
        needle centre (the impulse, along n, leaves it unchanged).
    om : float
        Needle angular velocity before the contact.
    alpha, vs : float
        Restitution and snap speed v_s (velocity units, >= 0).
    m, inertia : float
        m/M and I/(M L^2).

    Returns
    -------
    (J, gout, outcome, not_approaching)
        J along n on the needle, as in :func:`contact_impulse`. The separation speed is
        alpha * g_in, snapped to 0 when alpha < 1 and alpha g_in <= v_s. A contact left at
        zero separation has outcome SLIDE when the constraint force (S1) then pushes
        (side * lam' * omega' > 0, omega' the angular velocity after the impulse); when it
        would not, outcome RELEASE if alpha g_in = 0 (alpha = 0, or a contact not
        approaching: zero separation speed, the face falling away), else BOUNCE at
        alpha g_in. Every other contact is a
        BOUNCE; alpha = 1 is never snapped (TANGENT_PUSH off an exactly tangential
        contact, as in :func:`contact_impulse`).
    """
    gin = side * g
    not_approaching = gin <= 0.0
    if not_approaching:
        gin = 0.0
    gout = alpha * gin
    k = 1.0 / m + 1.0 + lam * lam / inertia
    if alpha < 1.0 and gout <= vs:
        J = -g / k
        if side * lamdot * (om + lam * J / inertia) > 0.0:
            return J, 0.0, SLIDE, not_approaching
        if gout == 0.0:
            return J, 0.0, RELEASE, not_approaching
    elif gout == 0.0:
        gout = TANGENT_PUSH
    return (-side * gout - g) / k, gout, BOUNCE, not_approaching


@_jit
def _orbit(lam, lamdot, om, mu, inertia, half):
    """The slide's orbit in the variable s of (S3) from the state (lam0, lam0', omega0).

    Returns (kind, a, sinh_form, s0, direction, length, l, 2E, kappa^2): the lever arm is
    lam(s) = a sinh(s) if sinh_form else a cosh(s), s = s0 + direction * sigma for sigma
    from 0 to length."""
    j0 = inertia + mu * lam * lam
    l = j0 * om
    two_e = mu * lamdot * lamdot + j0 * om * om
    if not two_e > 0.0:  # lam' = omega = 0: no slide (the force (S1) vanishes)
        return LIFT_OFF, lam, False, 0.0, -1.0, 0.0, l, 1.0, lam * lam
    kap2 = (j0 * lam * lam * om * om - inertia * lamdot * lamdot) / two_e
    sgn = 1.0 if lam > 0.0 else -1.0
    inward = lam * lamdot < 0.0
    if kap2 == 0.0:
        kap2 = _SEPARATRIX * lam * lam
    if kap2 > 0.0:
        kap = math.sqrt(kap2)
        s0 = math.asinh(abs(lamdot) * math.sqrt(j0 / two_e) / kap)
        if inward:
            return LIFT_OFF, sgn * kap, False, s0, -1.0, s0, l, two_e, kap2
        s1 = math.acosh(max(half / kap, 1.0))
        return TIP_EXIT, sgn * kap, False, s0, 1.0, max(s1 - s0, 0.0), l, two_e, kap2
    q = math.sqrt(-kap2)
    s0 = math.asinh(lam / q)
    s1 = math.asinh((half if lamdot > 0.0 else -half) / q)
    return TIP_EXIT, q, True, s0, (1.0 if s1 > s0 else -1.0), abs(s1 - s0), l, two_e, kap2


@_jit
def _lever(a, sinh_form, s):
    return a * math.sinh(s) if sinh_form else a * math.cosh(s)


@_jit
def _quad(a, sinh_form, s0, direction, length, mu, inertia):
    """(int sqrt(J) ds, int ds/sqrt(J)) over the s range of a slide, composite Gauss-Legendre."""
    n = max(1, int(math.ceil(length / SLIDE_PANEL)))
    h = length / n
    st = 0.0
    sw = 0.0
    for k in range(n):
        c = (k + 0.5) * h
        for i in range(SLIDE_NODES):
            x = _lever(a, sinh_form, s0 + direction * (c + 0.5 * h * _GL_X[i]))
            sj = math.sqrt(inertia + mu * x * x)
            st += _GL_W[i] * sj
            sw += _GL_W[i] / sj
    return 0.5 * h * st, 0.5 * h * sw


@_jit
def _state_on_orbit(a, sinh_form, s, lamdot0, l, two_e, mu, inertia):
    """(lam, lam', omega) at s on the orbit (lam^2 - kappa^2 = a^2 sinh^2 s or a^2 cosh^2 s)."""
    if sinh_form:
        lam = a * math.sinh(s)
        rad = a * math.cosh(s)
    else:
        lam = a * math.cosh(s)
        rad = a * math.sinh(s)
    j = inertia + mu * lam * lam
    speed = abs(rad) * math.sqrt(two_e / j)
    return lam, (speed if lamdot0 > 0.0 else -speed), l / j


@_jit
def slide_end(lam, lamdot, om, m, inertia, half):
    """End of the sliding phase that starts from (lam0, lam0', omega0), eqs (S2)-(S3).

    Parameters
    ----------
    lam, lamdot, om : float
        Lever arm (|lam| <= L/2), its rate lam' and the needle angular velocity at the
        start, the point on the needle with zero normal relative velocity and the force
        (S1) pushing (lam' omega != 0).
    m, inertia, half : float
        m/M, I/(M L^2) and L/2.

    Returns
    -------
    (kind, duration, lam1, lamdot1, om1, dtheta)
        kind TIP_EXIT or LIFT_OFF; the duration (time units of the inputs); the lever arm,
        its rate and the angular velocity at the end (lam1' = 0 at lift-off); the turn
        theta1 - theta0 of the needle. The centre of mass moves uniformly throughout
        (:func:`slide_pair_state` gives the lab-frame state).
    """
    mu = m / (1.0 + m)
    kind, a, sinh_form, s0, direction, length, l, two_e, kap2 = _orbit(lam, lamdot, om, mu, inertia, half)
    qt, qw = _quad(a, sinh_form, s0, direction, length, mu, inertia)
    root = math.sqrt(two_e)
    if kind == LIFT_OFF:
        lam1 = a
        lamdot1 = 0.0
    else:
        lam1 = half if lamdot > 0.0 else -half
        speed = math.sqrt(two_e * max(half * half - kap2, 0.0) / (inertia + mu * half * half))
        lamdot1 = speed if lamdot > 0.0 else -speed
    om1 = l / (inertia + mu * lam1 * lam1)
    return kind, qt / root, lam1, lamdot1, om1, l * qw / root


@_jit
def _s_at_time(t, a, sinh_form, s0, direction, length, two_e, mu, inertia):
    """Distance sigma along the s range reached at time t (0 <= t <= duration): Newton on
    t(sigma) = int_0^sigma sqrt(J/2E), bracketed by [0, length]."""
    root = math.sqrt(two_e)
    lo = 0.0
    hi = length
    sig = 0.0
    for _ in range(100):
        ts = _quad(a, sinh_form, s0, direction, sig, mu, inertia)[0] / root
        err = ts - t
        if err > 0.0:
            hi = sig
        else:
            lo = sig
        x = _lever(a, sinh_form, s0 + direction * sig)
        step = err * root / math.sqrt(inertia + mu * x * x)
        new = sig - step
        if not (lo < new < hi):
            new = 0.5 * (lo + hi)
        if abs(new - sig) <= 1e-15 * (1.0 + sig) or hi - lo <= 1e-15 * (1.0 + hi):
            return new
        sig = new
    return sig


@_jit
def slide_state_at(t, lam, lamdot, om, m, inertia, half):
    """State at time t inside the slide that starts from (lam0, lam0', omega0).

    Same inputs as :func:`slide_end`, and t >= 0 (time since the start of the slide;
    clipped to its duration). Returns (lam, lamdot, om, dtheta) at t, dtheta the needle's
    turn since the start: for cutting a slide short when a third body interferes.
    """
    mu = m / (1.0 + m)
    kind, a, sinh_form, s0, direction, length, l, two_e, kap2 = _orbit(lam, lamdot, om, mu, inertia, half)
    root = math.sqrt(two_e)
    total = _quad(a, sinh_form, s0, direction, length, mu, inertia)[0] / root
    if t >= total:
        kind, duration, lam1, lamdot1, om1, dth = slide_end(lam, lamdot, om, m, inertia, half)
        return lam1, lamdot1, om1, dth
    if t <= 0.0:
        return lam, lamdot, om, 0.0
    sig = _s_at_time(t, a, sinh_form, s0, direction, length, two_e, mu, inertia)
    x, xd, w = _state_on_orbit(a, sinh_form, s0 + direction * sig, lamdot, l, two_e, mu, inertia)
    return x, xd, w, l * _quad(a, sinh_form, s0, direction, sig, mu, inertia)[1] / root


@_jit
def slide_pair_state(vcx, vcy, m, lam, lamdot, om, th):
    """Lab-frame velocities of a sliding pair and the point's position relative to the needle.

    (vcx, vcy): velocity of the pair's centre of mass; m = m/M; (lam, lamdot, om, th): the
    slide's state. With r = lam u, r' = lam' u + lam omega n and c = m/(M + m): the needle
    centre moves at V - c r', the point at V + (1 - c) r'. Returns (vx, vy, ux, uy, px, py):
    needle velocity, point velocity, point position minus needle centre.
    """
    cs = math.cos(th)
    sn = math.sin(th)
    wx = lamdot * cs - lam * om * sn
    wy = lamdot * sn + lam * om * cs
    c = m / (1.0 + m)
    return (vcx - c * wx, vcy - c * wy, vcx + (1.0 - c) * wx, vcy + (1.0 - c) * wy, lam * cs, lam * sn)


@_jit
def slide_integrals(t_stop, lam, lamdot, om, th, vcx, vcy, m, inertia, half):
    """Time integrals over a slide of the needle's |v|^2, omega^2, (v.n)^2 and (v.u)^2.

    The slide starts from (lam0, lam0', omega0) at orientation th (inputs as in
    :func:`slide_end`), the pair's centre of mass moving at (vcx, vcy); the integrals run
    from its start to min(t_stop, duration). Same composite Gauss-Legendre rule in s as
    (S3); theta at each node is integrated by a Gauss rule of its own from the panel's
    start. For the MD's time averages (the encounter operator takes no time).
    Returns (int |v|^2 dt, int omega^2 dt, int (v.n)^2 dt, int (v.u)^2 dt), v the needle
    centre's velocity, n and u the needle's normal and axis.
    """
    mu = m / (1.0 + m)
    kind, a, sinh_form, s0, direction, length, l, two_e, kap2 = _orbit(lam, lamdot, om, mu, inertia, half)
    root = math.sqrt(two_e)
    if t_stop < _quad(a, sinh_form, s0, direction, length, mu, inertia)[0] / root:
        length = _s_at_time(max(t_stop, 0.0), a, sinh_form, s0, direction, length, two_e, mu, inertia)
    n = max(1, int(math.ceil(length / SLIDE_PANEL)))
    h = length / n
    theta_start = th
    i_v2 = 0.0
    i_om2 = 0.0
    i_vn2 = 0.0
    i_vu2 = 0.0
    for k in range(n):
        left = k * h
        for i in range(SLIDE_NODES):
            dx = 0.5 * h * (1.0 + _GL_X[i])   # node's distance from the panel's start
            # theta at the node: its own Gauss rule on [left, left + dx]
            sw = 0.0
            for j in range(SLIDE_NODES):
                y = _lever(a, sinh_form, s0 + direction * (left + 0.5 * dx * (1.0 + _GL_X[j])))
                sw += _GL_W[j] / math.sqrt(inertia + mu * y * y)
            theta = theta_start + l * 0.5 * dx * sw / root
            x, xd, w = _state_on_orbit(a, sinh_form, s0 + direction * (left + dx), lamdot, l, two_e, mu, inertia)
            dt_ds = math.sqrt((inertia + mu * x * x) / two_e)
            vx, vy, ux, uy, px, py = slide_pair_state(vcx, vcy, m, x, xd, w, theta)
            cs = math.cos(theta)
            sn = math.sin(theta)
            vu = vx * cs + vy * sn
            vn = vy * cs - vx * sn
            wt = _GL_W[i] * dt_ds
            i_v2 += wt * (vx * vx + vy * vy)
            i_om2 += wt * w * w
            i_vn2 += wt * vn * vn
            i_vu2 += wt * vu * vu
        theta_start += l * _quad(a, sinh_form, s0 + direction * left, direction, h, mu, inertia)[1] / root
    f = 0.5 * h
    return f * i_v2, f * i_om2, f * i_vn2, f * i_vu2


@_jit
def release_time(lam, lamdot, om, side):
    """Time after a release with zero normal relative velocity before which the point
    cannot touch the needle again, the first-contact search's start.

    The point is on the needle at lam, moving at lam' along the axis, with the normal
    velocity of the face (a lift-off, or a RELEASE of :func:`slide_contact`). Free flight
    then gives, with y = |omega| t, sg = sign(omega), side * d(t) =
    A (sin y - y cos y) + B y sin y, A = -side sg lam, B = -side sg lam'/|omega|, where B >= 0
    (the face does not push). That is > 0 on 0 < y <= 1 when A >= 0, and, since
    sin y - y cos y <= y^3/3 and y sin y >= y^2 - y^4/6, on 0 < y <= B/|A| when A < 0.
    Returns y0/|omega| with y0 = 1 or min(1, B/|A|); inf when omega = 0 (the point moves
    along the needle's line and leaves the disk without a contact); 0 when B < 0 (not a
    release: no guarantee).
    """
    if om == 0.0:
        return math.inf
    w = abs(om)
    sg = 1.0 if om > 0.0 else -1.0
    a = -side * sg * lam
    b = -side * sg * lamdot / w
    if b < 0.0:
        return 0.0
    if a >= 0.0:
        return 1.0 / w
    return min(1.0, b / (-a)) / w
