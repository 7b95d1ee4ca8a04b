"""Plain, slow references of the sliding phase and of an encounter with slides.

Nothing here is used by the kernels. :func:`slide` integrates the constrained motion of a
needle and a point in sustained frictionless contact in the LAB frame, from Newton's laws
(no conserved quantity is used): needle centre X, velocity V, orientation theta, angular
velocity omega; point Y, velocity U; r = Y - X, u = (cos theta, sin theta),
n = (-sin theta, cos theta), lam = r.u. The contact force is N n on the point and -N n on
the needle at lam u (torque -N lam):

    M X'' = -N n,    m Y'' = N n,    I theta'' = -N lam.

N is what keeps the constraint C = r.n at zero: C'' = r''.n - 2 omega r'.u - omega' lam
- omega^2 r.n = 0 with r'' = N n (1/m + 1/M) and omega' = -N lam/I gives

    N = (2 omega r'.u + omega^2 r.n) / (1/m + 1/M + lam^2/I).

scipy's DOP853 integrates that to the first of two events: side * N falls through zero
(lift-off) or |lam| reaches L/2 (tip exit). The state also carries the time integrals
of |V|^2, omega^2, (V.n)^2 and (V.u)^2.

:func:`encounter` follows one two-body encounter (the point entering the disk |r| <= L/2)
with the MD tests' grid-scan first-contact search
(:func:`needlebath.reference.contact.first_contact_scan`), the collision rule and the
snap speed written out plainly, and :func:`slide` for every sliding phase.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["slide", "encounter"]


def _frame(theta):
    return np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])


def _force(y, m, M, inertia):
    X, V, th, om, Y, U = y[0:2], y[2:4], y[4], y[5], y[6:8], y[8:10]
    u, n = _frame(th)
    r = Y - X
    rd = U - V
    lam = float(r @ u)
    N = (2.0 * om * float(rd @ u) + om * om * float(r @ n)) / (1.0 / m + 1.0 / M + lam * lam / inertia)
    return N, lam, u, n


def slide(x_needle, v_needle, theta, omega, x_point, v_point, *, side, m, inertia, M=1.0, half=0.5,
          t_max=1e3, rtol=1e-13, atol=1e-15):
    """Integrate a slide from the given lab-frame state to lift-off or tip exit.

    The point must start on the needle (r.n = 0) with zero normal relative velocity.

    Parameters
    ----------
    x_needle, v_needle : sequence of float
        The needle's centre (L) and velocity (sqrt(T/M)), shape (2,).
    theta : float
        The needle's angle (rad).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    x_point, v_point : sequence of float
        The point's position (L) and velocity (sqrt(T/M)), shape (2,).
    side : int
        +1 or -1: the side of the needle the point is on; lift-off is side * N falling
        through zero.
    m : float
        The point's mass.
    inertia : float
        The needle's moment of inertia I, in M L^2.
    M : float
        The needle's mass.
    half : float
        The needle's half-length L/2: tip exit is abs(lam) reaching it.
    t_max : float
        The longest slide integrated, in L sqrt(M/T).
    rtol, atol : float
        DOP853's relative and absolute tolerances.

    Returns
    -------
    dict
        ``kind`` ("tip" or "lift-off"), ``duration``, final ``x_needle``, ``v_needle``,
        ``theta``, ``omega``, ``x_point``, ``v_point``, ``lam``, the time integrals
        ``int_v2``, ``int_om2``, ``int_vn2``, ``int_vu2`` of abs(V)^2, omega^2, (V.n)^2 and
        (V.u)^2 over the slide, and ``sol`` (the solve_ivp result, dense output).

    Raises
    ------
    RuntimeError
        When neither event happens before ``t_max``.
    """
    def rhs(t, y):
        N, lam, u, n = _force(y, m, M, inertia)
        V = y[2:4]
        om = y[5]
        out = np.empty(14)
        out[0:2] = V
        out[2:4] = -N * n / M
        out[4] = om
        out[5] = -N * lam / inertia
        out[6:8] = y[8:10]
        out[8:10] = N * n / m
        out[10] = float(V @ V)
        out[11] = om * om
        out[12] = float(V @ n) ** 2
        out[13] = float(V @ u) ** 2
        return out

    def liftoff(t, y):
        return side * _force(y, m, M, inertia)[0]

    def tip(t, y):
        return abs(_force(y, m, M, inertia)[1]) - half

    liftoff.terminal = tip.terminal = True
    liftoff.direction = -1.0
    tip.direction = 1.0
    y0 = np.concatenate([x_needle, v_needle, [theta, omega], x_point, v_point, np.zeros(4)]).astype(float)
    sol = solve_ivp(rhs, (0.0, t_max), y0, method="DOP853", rtol=rtol, atol=atol, events=(liftoff, tip),
                    dense_output=True)
    if sol.status != 1:
        raise RuntimeError(f"slide reference: no lift-off or tip exit before t = {t_max}")
    kind = "lift-off" if len(sol.t_events[0]) else "tip"
    y = sol.y_events[0][0] if kind == "lift-off" else sol.y_events[1][0]
    t = float(sol.t_events[0][0] if kind == "lift-off" else sol.t_events[1][0])
    u, _ = _frame(y[4])
    return {"kind": kind, "duration": t, "x_needle": y[0:2], "v_needle": y[2:4], "theta": float(y[4]),
            "omega": float(y[5]), "x_point": y[6:8], "v_point": y[8:10], "lam": float((y[6:8] - y[0:2]) @ u),
            "int_v2": float(y[10]), "int_om2": float(y[11]), "int_vn2": float(y[12]), "int_vu2": float(y[13]),
            "sol": sol}


def encounter(v, omega, u, b, theta, *, restitution, snap_speed, m, inertia, M=1.0, half=0.5, grid=40_001,
              max_contacts=200):
    """One encounter in the exact collapse model, by plain stepping.

    A contact of approach speed g_in leaves separation alpha g_in, set to 0 when alpha < 1
    and alpha g_in <= snap_speed; at zero separation the pair slides (:func:`slide`) when the
    contact force 2 mu I lam' omega/(I + mu lam^2) (sign side, mu = m M/(m + M)) pushes;
    when it does not, the contact is a plain bounce at alpha g_in (for alpha > 0) or a
    release at zero separation (alpha = 0). After a release or lift-off the scan restarts on
    a geometric grid of times once side * d exceeds 1e-9 (the face falling away from the
    point is clear of it by then); a slide that ends at a tip ends the encounter.

    Parameters
    ----------
    v : sequence of float
        The needle's velocity, shape (2,), in sqrt(T/M).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    u : sequence of float
        The entering point's velocity, shape (2,), in sqrt(T/M).
    b : float
        The impact parameter, in L (entry at
        :func:`needlebath.reference.encounter.entry_position`).
    theta : float
        The needle's angle at entry (rad).
    restitution : float
        Normal restitution coefficient alpha.
    snap_speed : float
        The separation speed at or below which an inelastic contact ends at zero
        separation, in sqrt(T/M).
    m : float
        The point's mass.
    inertia : float
        The needle's moment of inertia I, in M L^2.
    M : float
        The needle's mass.
    half : float
        The needle's half-length L/2, the disk's radius.
    grid : int
        Grid times of each first-contact scan.
    max_contacts : int
        The most contacts followed.

    Returns
    -------
    tuple
        (v', omega', u', events), events the list of ("contact", t, lam, g_in) and
        ("slide", t, kind, duration).

    Raises
    ------
    RuntimeError
        Beyond ``max_contacts`` contacts.
    """
    from needlebath.reference.encounter import entry_position
    from needlebath.reference.contact import disk_window, first_contact_scan, signed_distance

    v = np.array(v, dtype=float)
    u = np.array(u, dtype=float)
    x1 = np.zeros(2)
    x2 = entry_position(u - v, b)
    t = 0.0
    side = None
    events = []
    restart = 0.0
    ncontacts = 0
    while True:
        p = x2 - x1
        dv = u - v
        win = disk_window(p, dv, half)
        if win is None or win[1] <= 0.0:
            break
        t0, t1 = max(win[0], 0.0), win[1]
        if side is None:
            d, _ = signed_distance(p, dv, theta, omega, t0)
            side = 1 if float(d) > 0 else -1
        t0 = max(t0, restart)
        if t0 >= t1:
            break
        tc = first_contact_scan(p, dv, theta, omega, side, t0, t1, grid=grid)
        if tc is None:
            break
        x1, x2, theta = x1 + v * tc, x2 + u * tc, theta + omega * tc
        t += tc
        ncontacts += 1
        if ncontacts > max_contacts:
            raise RuntimeError("encounter reference: too many contacts")
        e_u, e_n = _frame(theta)
        lam = float((x2 - x1) @ e_u)
        g = float((v - u) @ e_n) + lam * omega
        gin = max(side * g, 0.0)
        events.append(("contact", t, lam, gin))
        gout = restitution * gin
        snapped = restitution < 1.0 and gout <= snap_speed
        if snapped:
            gout = 0.0
        # plain rule: the impulse that sets the normal relative velocity to -side * gout
        J = (-side * gout - g) / (1.0 / m + 1.0 / M + lam * lam / inertia)
        v2, om2, u2 = v + J * e_n / M, omega + lam * J / inertia, u - J * e_n / m
        lamdot = float((u - v) @ e_u)
        mu = m * M / (m + M)
        force = 2.0 * mu * inertia * lamdot * om2 / (inertia + mu * lam * lam)
        if snapped and side * force <= 0.0 and restitution > 0.0:
            # the face does not push: a plain bounce at alpha g_in
            gout = restitution * gin
            J = (-side * gout - g) / (1.0 / m + 1.0 / M + lam * lam / inertia)
            v2, om2, u2 = v + J * e_n / M, omega + lam * J / inertia, u - J * e_n / m
            snapped = False
        v, omega, u = v2, om2, u2
        restart = 1e-9
        if not snapped:
            continue
        if side * force > 0.0:
            # the point onto the needle exactly (roundoff of the free flight removed)
            x2 = x1 + lam * e_u
            s = slide(x1, v, theta, omega, x2, u, side=side, m=m, inertia=inertia, M=M, half=half)
            events.append(("slide", t, s["kind"], s["duration"]))
            t += s["duration"]
            x1, v, theta, omega, x2, u = (s["x_needle"], s["v_needle"], s["theta"], s["omega"], s["x_point"],
                                          s["v_point"])
            if s["kind"] == "tip":
                break
        # a release or lift-off: restart the scan where side * d first exceeds 1e-9
        p, dv = x2 - x1, u - v
        for tr in np.geomspace(1e-12, 10.0, 2000):
            d, _ = signed_distance(p, dv, theta, omega, tr)
            if side * float(d) > 1e-9:
                restart = float(tr)
                break
        else:
            restart = math.inf
    return v, omega, u, events
