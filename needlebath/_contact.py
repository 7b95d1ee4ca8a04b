"""The needle-point contact, shared by the explicit MD and the encounter operator (numba).

One implementation of each piece that a two-body needle-point motion needs (PHYSICS.md,
"Collision rule" and "Explicit event-driven MD"); :mod:`needlebath.explicit_md._kernel`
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

Reduced units M = L = 1 (the impulse's 1/M is written 1.0).
"""

from __future__ import annotations

import math

from needlebath._numba import jit

__all__ = ["first_contact", "entry_side", "chord_exit", "contact_lever", "contact_impulse",
           "MAXIT", "CONTACT_EPS", "DEFAULT_COLLAPSE_SPEED"]

#: Default collapse speed v_c of the regularisation of inelastic collapse, units of
#: sqrt(T/M): no contact leaves the pair separating slower than v_c when alpha < 1.
DEFAULT_COLLAPSE_SPEED = 1e-2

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
    """Normal impulse of one needle-point contact (PHYSICS.md "Collision rule", paper eq 7).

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
