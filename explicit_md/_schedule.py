"""Scheduling of the MD's point events (numba): where the needle and a point are at time t,
and when a point's next event is.

Private module; the layout of the arrays is in ``_layout``. Relative to the needle centre a
point is at r(t) = p + dv t, the axis is u = (cos th, sin th), the normal
n = (-sin th, cos th), th(t) = th0 + omega t; the signed distance d = r.n has
d' = dv.n - omega lam and d'' = -2 omega dv.u - omega^2 d, lam = r.u (docs/physics.md "Explicit event-driven MD",
"Explicit event-driven MD"). A contact needs |r| <= L/2 (the disk swept by the needle),
and inside that disk every root of d lies on the segment.

Every point has exactly one pending event in the heap (``_heap``). A point far from the
needle is *inactive*: its only events are its wall time PTW and a wake-up time, the
earliest time it could come within R_wake of the needle centre given (a) a cap c on the
needle speed and (b) the confinement square |X|, |Y| <= W of the needle centre
(``_geometry.cone_wake``). The needle may exceed the cap: the excess displacement
S_EXC = int (|V| - c)+ dt is integrated exactly (|V| is constant between collisions) and
every point is re-planned before it uses up the slack R_wake - L/2 - 0.05, so no point
ever enters the disk |r| <= L/2 unexamined. An *active* point (within R_act of the needle
centre) has its disk entry, its exit from the active zone, and inside the disk its first
contact (``needlebath._contact.first_contact``) or its exit; the active points are
re-examined whenever the needle's velocity changes.
"""

from __future__ import annotations

import math

from needlebath._contact import chord_exit, entry_side, first_contact
from needlebath._flux import equilibrium_entry_rates
from needlebath._numba import jit

from ._geometry import cone_wake, square_exit, wall_time
from ._heap import heap_update
from ._layout import (ACT, A_EFLUX, A_EKIN_FRESH, A_EKIN_RET, A_ENCOUNTERS, A_ENTER, A_ENTER_RET, A_CROWDED, A_FLUX,
                      A_INSIDE, A_OVERLAPPED, A_PASSAGES, A_REPLAN, A_TIME, A_V2, A_VA2, A_VN2, A_W2,
                      CONT, CROWD, C_NACT, C_NIN, EVT, EV_CONTACT, EV_DEACT, EV_ENTER, EV_EXIT,
                      EV_RESCAN, EV_WAKE, EV_WALL, HIT, IND, PENT, PHIT, PT, PTC, PTW, PVX, PVY, PX,
                      PY, P_CAP0, P_EPS, P_HALF, P_HALFBOX, P_M, P_RACT, P_RWAKE, P_SIG, P_SLACK, P_T,
                      P_WCONF, P_WSQ, SIDE, S_CAP, S_EXC, S_OM, S_ORIGIN, S_SHIFTX, S_SHIFTY, S_T,
                      S_TBATH, S_TCONF, S_TEXC, S_TH, S_TN, S_TSAMP, S_VX, S_VY, S_X, S_Y, WALLID)

INF = math.inf

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


# ---- the needle and the points in free flight -------------------------------------------
@_inline
def needle_at(fs, t):
    """Needle centre (x, y) and angle theta at time t (free flight from S_TN)."""
    dt = t - fs[S_TN]
    return fs[S_X] + fs[S_VX] * dt, fs[S_Y] + fs[S_VY] * dt, fs[S_TH] + fs[S_OM] * dt


@_jit
def advance_point(i, t, fpt):
    """Move point i on its straight line to time t."""
    dt = t - fpt[i, PT]
    fpt[i, PX] += fpt[i, PVX] * dt
    fpt[i, PY] += fpt[i, PVY] * dt
    fpt[i, PT] = t


@_jit
def advance_needle(t, fs, fp, acc):
    """Move the needle in free flight to time t, accumulating the time integrals.

    acc gains dt, |V|^2 dt, omega^2 dt and the exact integrals of the normal and axial
    components while the needle turns: with V constant and th = th0 + omega s,
    (V.n)^2 = |V|^2/2 - ((vx^2 - vy^2)/2) cos 2th - vx vy sin 2th, integrated in closed form
    (|omega| dt <= 1e-9: cos 2th0 dt, sin 2th0 dt). It gains the equilibrium fluxes into
    the needle's disk at the flight's velocity V (``needlebath._flux``, sd = sqrt(T/m)):
    E|u - V| dt = sd f1(|V|/sd) dt and E[|u - V| m u^2/2] dt = (m sd^3/2) f2(|V|/sd) dt, the
    denominators of the arrival measures. S_EXC gains the displacement beyond the speed
    cap, (|V| - c)+ dt.
    """
    dt = t - fs[S_TN]
    if dt <= 0.0:
        return
    vx = fs[S_VX]
    vy = fs[S_VY]
    om = fs[S_OM]
    acc[A_TIME] += dt
    acc[A_V2] += (vx * vx + vy * vy) * dt
    sp = math.sqrt(vx * vx + vy * vy)
    if sp > fs[S_CAP]:
        fs[S_EXC] += (sp - fs[S_CAP]) * dt
    rate, erate = equilibrium_entry_rates(sp, fp[P_SIG], fp[P_M])
    acc[A_FLUX] += rate * dt
    acc[A_EFLUX] += erate * dt
    acc[A_W2] += om * om * dt
    th0 = fs[S_TH]
    v2 = vx * vx + vy * vy
    c2 = 0.5 * (vx * vx - vy * vy)
    s2 = vx * vy
    if abs(om) * dt > 1e-9:
        ic = (math.sin(2.0 * (th0 + om * dt)) - math.sin(2.0 * th0)) / (2.0 * om)
        is_ = -(math.cos(2.0 * (th0 + om * dt)) - math.cos(2.0 * th0)) / (2.0 * om)
    else:
        ic = math.cos(2.0 * th0) * dt
        is_ = math.sin(2.0 * th0) * dt
    vn2 = 0.5 * v2 * dt - c2 * ic - s2 * is_
    acc[A_VN2] += vn2
    acc[A_VA2] += v2 * dt - vn2
    fs[S_X] += vx * dt
    fs[S_Y] += vy * dt
    fs[S_TH] += om * dt
    fs[S_TN] = t


@_jit
def set_wall(i, t, fp, fpt, ipt):
    """PTW and WALLID of point i (at time t): when and at which wall its line leaves the
    window [-B/2, B/2]^2."""
    tau, wid = wall_time(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[P_HALFBOX])
    fpt[i, PTW] = t + tau
    ipt[i, WALLID] = wid


# ---- the active zone ----------------------------------------------------------------------
@_inline
def activate(i, alist, apos, nact):
    """Append point i to the list of active points; returns the new length."""
    alist[nact] = i
    apos[i] = nact
    return nact + 1


@_inline
def deactivate(i, alist, apos, nact):
    """Remove point i from the list of active points; returns the new length."""
    k = apos[i]
    last = alist[nact - 1]
    alist[k] = last
    apos[last] = k
    apos[i] = -1
    return nact - 1


@_inline
def wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt):
    """Activate point i if it is inactive and within R_act of the needle centre (a wake-up;
    also what the immediate wake-up of a point that joins the simulation would do)."""
    xn, yn, th = needle_at(fs, t)
    dx = fpt[i, PX] - xn
    dy = fpt[i, PY] - yn
    ra = fp[P_RACT]
    if ipt[i, ACT] == 0 and dx * dx + dy * dy < ra * ra:
        ipt[i, ACT] = 1
        ipt[i, IND] = 0
        cnt[C_NACT] = activate(i, alist, apos, cnt[C_NACT])


@_inline
def place_at_start(i, x, y, cs, sn, fp, ipt, alist, apos, cnt):
    """Mark point i at (x, y) at the start, the needle at the origin with axis (cs, sn):
    active within R_act, inside the needle's disk within L/2 (on the side sign(d))."""
    r2 = x * x + y * y
    if r2 < fp[P_RACT] ** 2:
        ipt[i, ACT] = 1
        cnt[C_NACT] = activate(i, alist, apos, cnt[C_NACT])
        if r2 < fp[P_HALF] ** 2:
            ipt[i, IND] = 1
            cnt[C_NIN] += 1
            d = y * cs - x * sn
            ipt[i, SIDE] = 1 if d > 0.0 else -1


@_jit
def enter_disk(i, t, fs, fpt, ipt):
    """Record the side of the needle point i is on as it enters the disk |r| <= L/2.

    The side is read once, here: a point cannot change side inside the disk without a
    collision, and reading sign(d) after a contact would see roundoff of either sign.
    """
    xn, yn, th = needle_at(fs, t)
    dx = fpt[i, PX] - xn
    dy = fpt[i, PY] - yn
    ipt[i, SIDE] = entry_side(dx, dy, fpt[i, PVX] - fs[S_VX], fpt[i, PVY] - fs[S_VY],
                              math.cos(th), math.sin(th), fs[S_OM])


@_jit
def disk_entered(i, t, fs, fp, acc, fpt, ipt, cnt):
    """Point i crosses into the needle's disk at time t: its side (``enter_disk``), and the
    counters of entries: fresh or returning (it has hit the needle since its emission), its
    kinetic energy m u^2/2, the points already inside."""
    enter_disk(i, t, fs, fpt, ipt)
    ipt[i, IND] = 1
    e = 0.5 * fp[P_M] * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2)
    if ipt[i, HIT] != 0:
        acc[A_ENTER_RET] += 1.0
        acc[A_EKIN_RET] += e
    else:
        acc[A_EKIN_FRESH] += e
    nin = cnt[C_NIN]
    acc[A_INSIDE] += nin
    ipt[i, CROWD] = 1 if nin > 0 else 0
    if nin > 0:
        acc[A_CROWDED] += 1.0
    fpt[i, PENT] = acc[A_ENTER]
    acc[A_ENTER] += 1.0
    ipt[i, PHIT] = 0
    cnt[C_NIN] = nin + 1


@_inline
def disk_left(i, acc, fpt, ipt, cnt):
    """Point i leaves the needle's disk: a completed passage, an encounter if it had a
    contact, overlapped if another point was inside at its entry or entered since."""
    ipt[i, IND] = 0
    ipt[i, CONT] = 0
    cnt[C_NIN] -= 1
    acc[A_PASSAGES] += 1.0
    if ipt[i, PHIT] != 0:
        acc[A_ENCOUNTERS] += 1.0
    if ipt[i, CROWD] != 0 or acc[A_ENTER] > fpt[i, PENT] + 1.0:
        acc[A_OVERLAPPED] += 1.0
    ipt[i, PHIT] = 0


@_inline
def conf_time(fs, fp):
    """S_TCONF: when the needle centre leaves the confinement square |X|, |Y| <= W."""
    fs[S_TCONF] = fs[S_TN] + square_exit(fs[S_X], fs[S_Y], fs[S_VX], fs[S_VY], fp[P_WCONF])


# ---- the next event of a point ------------------------------------------------------------
@_jit
def schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos):
    """Point i's next event from time t, and its key in the heap.

    The earliest of: PTW (EV_WALL); inactive: the wake-up time (EV_WAKE); active outside
    the disk: the entry into the disk along a chord through its interior (EV_ENTER; a
    tangent or outgoing line at the rim is no entry), else the exit from the active zone
    (EV_DEACT); inside the disk: the first contact before the chord's exit (EV_CONTACT),
    a suspended search (EV_RESCAN) or the exit (EV_EXIT).
    """
    tw = fpt[i, PTW]
    xn, yn, th = needle_at(fs, t)
    dtp = t - fpt[i, PT]
    px = fpt[i, PX] + fpt[i, PVX] * dtp - xn
    py = fpt[i, PY] + fpt[i, PVY] * dtp - yn
    ev = EV_WALL
    te = tw
    if ipt[i, ACT] == 0:
        w = fp[P_WSQ]
        tau = cone_wake(px, py, fpt[i, PVX], fpt[i, PVY], fp[P_RWAKE], fs[S_CAP],
                        xn, yn, w, tw - t)
        if t + tau < te:
            te = t + tau
            ev = EV_WAKE
    else:
        dvx = fpt[i, PVX] - fs[S_VX]
        dvy = fpt[i, PVY] - fs[S_VY]
        A = dvx * dvx + dvy * dvy
        b = px * dvx + py * dvy
        p2 = px * px + py * py
        h = fp[P_HALF]
        cd = p2 - h * h
        if ipt[i, IND] == 0:
            disc = b * b - A * cd
            if b < 0.0 and disc > 0.0:
                tau = cd / (-b + math.sqrt(disc))
                if tau < 0.0:
                    tau = 0.0
                evk = EV_ENTER
            else:
                # no chord: the point leaves the active zone (radius R_act)
                ra = fp[P_RACT]
                ca = p2 - ra * ra
                evk = EV_DEACT
                if ca >= 0.0 or A == 0.0:
                    tau = 0.0 if ca >= 0.0 else INF
                else:
                    tau = (-b + math.sqrt(b * b - A * ca)) / A
            if t + tau < te:
                te = t + tau
                ev = evk
        else:
            t2 = chord_exit(A, b, cd)
            tlim = min(t2, tw - t)
            tc, status = first_contact(px, py, dvx, dvy, th, fs[S_OM], float(ipt[i, SIDE]),
                                       0.0, tlim, h, fp[P_EPS])
            if status == 1:
                evk = EV_CONTACT
                tau = tc
            elif status == 2:
                evk = EV_RESCAN
                tau = tc
            else:
                evk = EV_EXIT
                tau = t2
            if t + tau < te:
                te = t + tau
                ev = evk
    ipt[i, EVT] = ev
    heap_update(hkey, hid, hpos, i, te)


# ---- the speed cap and the excess displacement --------------------------------------------
@_inline
def exc_time(fs, fp):
    """S_TEXC: when the needle's excess displacement S_EXC (beyond c times the elapsed
    time) would use up the slack R_wake - L/2 - 0.05 the wake-up times leave (a re-plan)."""
    sp = math.sqrt(fs[S_VX] ** 2 + fs[S_VY] ** 2)
    if sp > fs[S_CAP]:
        fs[S_TEXC] = fs[S_TN] + max(fp[P_SLACK] - fs[S_EXC], 0.0) / (sp - fs[S_CAP])
    else:
        fs[S_TEXC] = INF


@_inline
def update_cap(t, fs, fp, acc):
    """Move the needle to t and set the speed cap c to P_CAP0 times its measured rms speed
    per component (sqrt(T) before 20 time units), at least 0.05 sqrt(T); S_EXC restarts."""
    advance_needle(t, fs, fp, acc)
    if acc[A_TIME] > 20.0:
        sig = math.sqrt(0.5 * acc[A_V2] / acc[A_TIME])
    else:
        sig = math.sqrt(fp[P_T])
    fs[S_CAP] = max(fp[P_CAP0] * sig, 0.05 * math.sqrt(fp[P_T]))
    fs[S_EXC] = 0.0
    acc[A_REPLAN] += 1.0


# ---- origins of space and time ------------------------------------------------------------
@_inline
def shift_origin(t, fs, fp, acc):
    """Move the needle to t and the origin of window coordinates onto its centre; returns
    the shift (sx, sy) (L), added to S_SHIFTX, S_SHIFTY. Points keep their coordinates."""
    advance_needle(t, fs, fp, acc)
    sx = fs[S_X]
    sy = fs[S_Y]
    fs[S_X] = 0.0
    fs[S_Y] = 0.0
    fs[S_SHIFTX] += sx
    fs[S_SHIFTY] += sy
    return sx, sy


@_jit
def rebase(t0, fs, fpt, hkey):
    """Shift the origin of time to t0 (keeps absolute times small, so roundoff stays
    ~1e-14): every stored time loses t0, S_ORIGIN gains it."""
    n = fpt.shape[0]
    for i in range(n):
        fpt[i, PT] -= t0
        fpt[i, PTW] -= t0
        fpt[i, PTC] -= t0
        hkey[i] -= t0
    fs[S_TN] -= t0
    fs[S_T] -= t0
    fs[S_TCONF] -= t0
    fs[S_TSAMP] -= t0
    fs[S_TBATH] -= t0
    fs[S_TEXC] -= t0
    fs[S_ORIGIN] += t0
