"""Event-driven MD kernels (numba): one hard needle, non-interacting bath points, walls.

Private module. Everything is plain arrays so that a replica's state survives between
calls (the public wrapper runs the event loop in chunks for progress reports) and so
that each piece has a slow reference in ``explicit_md.reference`` for the tests.

Geometry (PHYSICS.md, "Explicit event-driven MD"): relative to the needle centre a
point is at r(t) = p + dv t, the needle axis is u = (cos th, sin th), the normal
n = (-sin th, cos th), th(t) = th0 + omega t. The signed distance d = r.n has
d' = dv.n - omega lam and d'' = -2 omega dv.u - omega^2 d, lam = r.u. A contact needs
|r| <= L/2 (the disk swept by the needle), and inside that disk every root of d lies
on the segment.

Event scheduling: every point has exactly one pending event in a 4-ary heap (wall,
wake-up, disk entry, disk exit, contact, deactivation). Points far from the needle
are *inactive*: their only events are wall hits and a wake-up time, the earliest time
they could come within ``R_wake`` of the needle centre given (a) a cap ``c`` on the
needle speed and (b) the confinement square |X|, |Y| <= W of the needle centre (the
window is re-centred on the needle when it leaves the square, which re-plans
everything). The needle may exceed the cap: the excess displacement
int (|V| - c)+ dt is integrated exactly (|V| is constant between collisions) and every
point is re-planned before it uses up the slack R_wake - L/2 - 0.05, so no point ever
enters the disk |r| <= L/2 unexamined. Only *active* points (within ``R_act`` of the
needle centre) are re-examined when the needle's velocity changes.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._contact import (chord_exit, contact_impulse, contact_lever, entry_side,
                                 first_contact)
from needlebath._numba import jit
from needlebath._rng import next_u64, normal_box_muller, uniform_open

# ---- layout of the state arrays ---------------------------------------------------------
# point floats fpt[i, :]
PX, PY, PVX, PVY, PT, PTW, PTC = 0, 1, 2, 3, 4, 5, 6
NPF = 8
# point ints ipt[i, :]
ACT, IND, SIDE, EVT, HIT, CONT, WALLID = 0, 1, 2, 3, 4, 5, 6
NPI = 8
# event types
EV_WALL, EV_WAKE, EV_ENTER, EV_EXIT, EV_CONTACT, EV_DEACT, EV_RESCAN, EV_NONE = 0, 1, 2, 3, 4, 5, 6, 7
# needle / global state fs[:]
S_X, S_Y, S_VX, S_VY, S_TH, S_OM, S_TN, S_T, S_ORIGIN, S_CAP, S_TCONF, S_TSAMP, S_TBATH, S_SHIFTX, S_SHIFTY, S_EXC, S_TEXC = range(17)
NFS = 20
# float parameters fp[:]
(P_HALFBOX, P_HALF, P_M, P_I, P_ALPHA, P_VC, P_T, P_RACT, P_RWAKE, P_WCONF, P_DTS, P_DTB,
 P_EPS, P_HVMAX, P_HWMAX, P_RMAX, P_REBASE, P_CAP0, P_SLACK, P_WSQ) = range(20)
NFP = 20
# int parameters ip[:]
I_WALLS, I_HIST, I_NBIN, I_NRB, I_REEMK, I_BATH, I_NX = range(7)
NIP = 10
# accumulators acc[:]
(A_TIME, A_V2, A_W2, A_COLL, A_RECOLL, A_CONTACT, A_EVENTS, A_WALLS, A_WAKES, A_REPLAN,
 A_RECENTRE, A_ANOM, A_PXW, A_PYW, A_REG, A_BATHN, A_HISTN, A_REEMN, A_RESCAN, A_ENTER,
 A_VN2, A_VA2, A_NOTAPP, A_EWALL) = range(24)
NACC = 32

# MAXIT (Frenkel-Maguire steps before a search is suspended, and resumed by an event),
# first_contact, the side on entry, the chord exit and the contact rule with its collapse
# regularisation live in needlebath._contact, shared with the encounter operator.
INF = np.inf

_jit = jit(error_model="python")


# ---- random numbers: the shared xoshiro256** (needlebath._rng) in a per-replica uint64[4]
# (reproducible whatever the thread a replica runs on; numba's global generator is per
# thread). rand_normal is the Box-Muller normal that defines the MD's trajectories.
rand_u64 = next_u64
rand_open = uniform_open
rand_normal = normal_box_muller


# ---- 4-ary heap of point indices keyed by their next event time (half the depth of a
# binary heap: fewer unpredictable branches per sift at N ~ 10^3 - 10^4) ----------------
@_jit
def heap_update(hkey, hid, hpos, i, key):
    """Set point i's key and restore the heap order (O(log N))."""
    k = hpos[i]
    n = hkey.shape[0]
    if key < hkey[k]:
        while k > 0:
            parent = (k - 1) >> 2
            if hkey[parent] <= key:
                break
            hkey[k] = hkey[parent]
            hid[k] = hid[parent]
            hpos[hid[k]] = k
            k = parent
    else:
        while True:
            c = 4 * k + 1
            if c >= n:
                break
            best = c
            bk = hkey[c]
            last = min(c + 4, n)
            for j in range(c + 1, last):
                if hkey[j] < bk:
                    bk = hkey[j]
                    best = j
            if bk >= key:
                break
            hkey[k] = bk
            hid[k] = hid[best]
            hpos[hid[k]] = k
            k = best
    hkey[k] = key
    hid[k] = i
    hpos[i] = k


@_jit
def heap_build(hkey, hid, hpos, keys):
    n = keys.shape[0]
    for i in range(n):
        hkey[i] = INF
        hid[i] = i
        hpos[i] = i
    for i in range(n):
        heap_update(hkey, hid, hpos, i, keys[i])


# ---- geometry ---------------------------------------------------------------------------
@_jit
def cone_wake(px, py, vx, vy, rw, c, xn, yn, w, tmax):
    """Earliest tau in [0, tmax] at which |p + v tau| <= rw + c tau AND the point lies in
    the square |x|, |y| <= w (both necessary for the point to come within rw of a needle
    whose speed is <= c and whose centre stays in the square |X|, |Y| <= w - rw).
    inf if never.

    (px, py) is the point relative to the needle centre (xn, yn); the square is in the
    coordinates of the window.
    """
    cq = px * px + py * py - rw * rw
    if cq <= 0.0:
        return 0.0
    a = vx * vx + vy * vy - c * c
    b = px * vx + py * vy - rw * c
    disc = b * b - a * cq
    if disc < 0.0:
        return INF
    sq = math.sqrt(disc)
    den = -b + sq
    if den <= 0.0:
        return INF
    r1 = cq / den
    if a > 0.0:
        r2 = den / a
    else:
        r2 = INF
    # slab test of the square (coordinates relative to the needle centre)
    lo = 0.0
    hi = tmax
    for k in range(2):
        p = px + xn if k == 0 else py + yn
        v = vx if k == 0 else vy
        if v == 0.0:
            if p < -w or p > w:
                return INF
        else:
            ta = (-w - p) / v
            tb = (w - p) / v
            if ta > tb:
                ta, tb = tb, ta
            if ta > lo:
                lo = ta
            if tb < hi:
                hi = tb
    if r1 > lo:
        lo = r1
    if r2 < hi:
        hi = r2
    if lo > hi:
        return INF
    return lo


@_jit
def wall_time(x, y, vx, vy, hb):
    """Time to the next wall of the square [-hb, hb]^2 and which (0: x-wall, 1: y-wall)."""
    tx = INF
    ty = INF
    if vx > 0.0:
        tx = (hb - x) / vx
    elif vx < 0.0:
        tx = (-hb - x) / vx
    if vy > 0.0:
        ty = (hb - y) / vy
    elif vy < 0.0:
        ty = (-hb - y) / vy
    if tx < 0.0:
        tx = 0.0
    if ty < 0.0:
        ty = 0.0
    if tx <= ty:
        return tx, 0
    return ty, 1


# ---- scheduling -------------------------------------------------------------------------
@_jit
def _needle_at(fs, t):
    dt = t - fs[S_TN]
    return fs[S_X] + fs[S_VX] * dt, fs[S_Y] + fs[S_VY] * dt, fs[S_TH] + fs[S_OM] * dt


@_jit
def enter_disk(i, t, fs, fpt, ipt):
    """Record the side of the needle point i is on as it enters the disk |r| <= L/2.

    The side is read once, here: a point cannot change side inside the disk without a
    collision, and reading sign(d) after a contact would see roundoff of either sign.
    """
    xn, yn, th = _needle_at(fs, t)
    dx = fpt[i, PX] - xn
    dy = fpt[i, PY] - yn
    ipt[i, SIDE] = entry_side(dx, dy, fpt[i, PVX] - fs[S_VX], fpt[i, PVY] - fs[S_VY],
                              math.cos(th), math.sin(th), fs[S_OM])


@_jit
def schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos):
    """Compute point i's next event from time t and update the heap."""
    tw = fpt[i, PTW]
    xn, yn, th = _needle_at(fs, t)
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
            # enter only along a chord through the disk interior, moving inwards (a
            # tangent or outgoing line at the rim is not an entry: no ping-pong)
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
            # inside the disk: exit time of the chord, and the first contact before it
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


@_jit
def _set_wall(i, t, fp, fpt, ipt):
    tau, wid = wall_time(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[P_HALFBOX])
    fpt[i, PTW] = t + tau
    ipt[i, WALLID] = wid


@_jit
def _advance_point(i, t, fpt):
    dt = t - fpt[i, PT]
    fpt[i, PX] += fpt[i, PVX] * dt
    fpt[i, PY] += fpt[i, PVY] * dt
    fpt[i, PT] = t


@_jit
def _advance_needle(t, fs, acc):
    """Move the needle in free flight to time t, accumulating the time integrals."""
    dt = t - fs[S_TN]
    if dt <= 0.0:
        return
    vx = fs[S_VX]
    vy = fs[S_VY]
    om = fs[S_OM]
    acc[A_TIME] += dt
    acc[A_V2] += (vx * vx + vy * vy) * dt
    # excess displacement beyond the speed cap assumed by the wake-up times
    sp = math.sqrt(vx * vx + vy * vy)
    if sp > fs[S_CAP]:
        fs[S_EXC] += (sp - fs[S_CAP]) * dt
    acc[A_W2] += om * om * dt
    # exact time integrals of the normal / axial components while the needle turns
    th0 = fs[S_TH]
    v2 = vx * vx + vy * vy
    # v_n = v.n(th): v_n^2 = v2/2 - (v2/2) cos(2(th - phi)), phi = atan2(vy, vx) + pi/2 ...
    # integrate cos(2 th) and sin(2 th) terms directly: v_n^2 = (vx^2 + vy^2)/2
    #   - ((vx^2 - vy^2)/2) cos 2th - vx vy sin 2th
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
def _conf_time(t, fs, fp):
    """Time at which the needle centre leaves the confinement square |X|, |Y| <= W."""
    w = fp[P_WCONF]
    tau = INF
    for k in range(2):
        x = fs[S_X] if k == 0 else fs[S_Y]
        v = fs[S_VX] if k == 0 else fs[S_VY]
        if v > 0.0:
            tk = (w - x) / v
        elif v < 0.0:
            tk = (-w - x) / v
        else:
            tk = INF
        if tk < tau:
            tau = tk
    if tau < 0.0:
        tau = 0.0
    fs[S_TCONF] = fs[S_TN] + tau


@_jit
def _exc_time(fs, fp):
    """Time at which the needle's excess displacement (beyond cap * elapsed time) would
    use up the slack R_wake - L/2 that the wake-up times leave: a full re-plan then."""
    sp = math.sqrt(fs[S_VX] ** 2 + fs[S_VY] ** 2)
    if sp > fs[S_CAP]:
        fs[S_TEXC] = fs[S_TN] + max(fp[P_SLACK] - fs[S_EXC], 0.0) / (sp - fs[S_CAP])
    else:
        fs[S_TEXC] = INF


@_jit
def replan(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos):
    """Re-plan every point with a speed cap adapted to the needle's measured speed.

    The wake-up times are valid as long as the needle's displacement since they were
    planned exceeds cap * elapsed by less than the slack; the excess is integrated
    exactly (|V| is constant between collisions) and a re-plan resets it.
    """
    _advance_needle(t, fs, acc)
    if acc[A_TIME] > 20.0:
        sig = math.sqrt(0.5 * acc[A_V2] / acc[A_TIME])
    else:
        sig = math.sqrt(fp[P_T])
    fs[S_CAP] = max(fp[P_CAP0] * sig, 0.05 * math.sqrt(fp[P_T]))
    fs[S_EXC] = 0.0
    acc[A_REPLAN] += 1.0
    replan_all(t, fs, fp, fpt, ipt, hkey, hid, hpos)
    _exc_time(fs, fp)


@_jit
def _activate(i, alist, apos, nact):
    alist[nact] = i
    apos[i] = nact
    return nact + 1


@_jit
def _deactivate(i, alist, apos, nact):
    k = apos[i]
    last = alist[nact - 1]
    alist[k] = last
    apos[last] = k
    apos[i] = -1
    return nact - 1


@_jit
def _maxwell(i, fp, fpt, rng):
    sig = math.sqrt(fp[P_T] / fp[P_M])
    fpt[i, PVX] = sig * rand_normal(rng)
    fpt[i, PVY] = sig * rand_normal(rng)


@_jit
def replan_all(t, fs, fp, fpt, ipt, hkey, hid, hpos):
    """Re-schedule every point (after a re-centring, a cap change or at start)."""
    n = fpt.shape[0]
    for i in range(n):
        _advance_point(i, t, fpt)
        _set_wall(i, t, fp, fpt, ipt)
        schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)


@_jit
def recentre(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, rng):
    """Shift the window (and the origin of coordinates) onto the needle centre.

    The bath far from the needle is homogeneous: points left outside the new window are
    moved by one box side into the newly covered strip (which has the same shape) with a
    fresh Maxwellian velocity (thermal walls) or their own velocity (specular walls, so
    that energy and momentum stay exactly conserved). Only points at least B/2 - W >= B/4
    from the needle are moved, far from any correlation with it.
    """
    _advance_needle(t, fs, acc)
    sx = fs[S_X]
    sy = fs[S_Y]
    fs[S_X] = 0.0
    fs[S_Y] = 0.0
    fs[S_SHIFTX] += sx
    fs[S_SHIFTY] += sy
    hb = fp[P_HALFBOX]
    n = fpt.shape[0]
    for i in range(n):
        _advance_point(i, t, fpt)
        x = fpt[i, PX] - sx
        y = fpt[i, PY] - sy
        moved = False
        if x > hb:
            x -= 2.0 * hb
            moved = True
        elif x < -hb:
            x += 2.0 * hb
            moved = True
        if y > hb:
            y -= 2.0 * hb
            moved = True
        elif y < -hb:
            y += 2.0 * hb
            moved = True
        fpt[i, PX] = x
        fpt[i, PY] = y
        if moved:
            ipt[i, HIT] = 0
            ipt[i, CONT] = 0
            if ip[I_WALLS] == 0:
                _maxwell(i, fp, fpt, rng)
    acc[A_RECENTRE] += 1.0
    _conf_time(t, fs, fp)
    fs[S_EXC] = 0.0
    replan_all(t, fs, fp, fpt, ipt, hkey, hid, hpos)
    _exc_time(fs, fp)


@_jit
def rebase(t0, fs, fpt, hkey):
    """Shift the origin of time to t0 (keeps absolute times small, so roundoff stays ~1e-14)."""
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


@_jit
def _hist_sample(ts, fs, fp, ip, acc, hist, hmom):
    dt = ts - fs[S_TN]
    th = fs[S_TH] + fs[S_OM] * dt
    cs = math.cos(th)
    sn = math.sin(th)
    vn = -fs[S_VX] * sn + fs[S_VY] * cs
    va = fs[S_VX] * cs + fs[S_VY] * sn
    om = fs[S_OM]
    nb_ = ip[I_NBIN]
    vals = (vn, va, om)
    for k in range(3):
        x = vals[k]
        xmax = fp[P_HVMAX] if k < 2 else fp[P_HWMAX]
        j = int((x + xmax) / (2.0 * xmax) * nb_)
        if 0 <= j < nb_:
            hist[k, j] += 1.0
        x2 = x * x
        hmom[k, 0] += x2
        hmom[k, 1] += x2 * x2
    acc[A_HISTN] += 1.0


@_jit
def _bath_sample(tb, fs, fp, ip, acc, fpt, bath, bathx):
    xn, yn, th = _needle_at(fs, tb)
    nr = ip[I_NRB]
    rmax = fp[P_RMAX]
    hb = fp[P_HALFBOX]
    nx = ip[I_NX]
    m = fp[P_M]
    n = fpt.shape[0]
    for i in range(n):
        dt = tb - fpt[i, PT]
        x = fpt[i, PX] + fpt[i, PVX] * dt
        y = fpt[i, PY] + fpt[i, PVY] * dt
        e = 0.5 * m * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2)
        r = math.sqrt((x - xn) ** 2 + (y - yn) ** 2)
        if r < rmax:
            k = int(r / rmax * nr)
            bath[k, 0] += 1.0
            bath[k, 1] += e
        jx = int((x + hb) / (2.0 * hb) * nx)
        if 0 <= jx < nx:
            bathx[jx, 0] += 1.0
            bathx[jx, 1] += e
    acc[A_BATHN] += 1.0


@_jit
def _collide(i, t, fs, fp, acc, fpt, ipt):
    """Needle-point collision (PHYSICS.md collision rule).

    Regularisation of inelastic collapse (named parameter v_c = fp[P_VC]): the pair
    leaves with normal speed max(alpha |g|, v_c), i.e. restitution alpha except that
    no collision leaves the pair separating slower than v_c. On the leading face of a
    turning needle the geometric bouncing sequence therefore ends, after
    log(v_c/|g|)/log(alpha) bounces, in elastic hops of normal speed v_c, which
    converge to frictionless sliding contact (bead on a rotating rod) as v_c -> 0;
    every hop lasts at least ~ 2 v_c / D2, so the run cannot stall. The energy this
    adds (grazing contacts with |g| < v_c) vanishes as v_c -> 0.
    """
    _advance_needle(t, fs, acc)
    _advance_point(i, t, fpt)
    th = fs[S_TH]
    cs = math.cos(th)
    sn = math.sin(th)
    rx = fpt[i, PX] - fs[S_X]
    ry = fpt[i, PY] - fs[S_Y]
    # the point must be on the segment: counted as an anomaly otherwise (tests assert 0)
    lam, anomalous = contact_lever(rx, ry, cs, sn, fp[P_HALF])
    if anomalous:
        acc[A_ANOM] += 1.0
    nx = -sn
    ny = cs
    m = fp[P_M]
    inertia = fp[P_I]
    g = (fs[S_VX] - fpt[i, PVX]) * nx + (fs[S_VY] - fpt[i, PVY]) * ny + lam * fs[S_OM]
    side = float(ipt[i, SIDE])
    vc = fp[P_VC]
    # the shared rule (needlebath._contact): approach speed side * g (a roundoff-level
    # contact with side * g <= 0 is processed with zero approach speed), separation speed
    # max(alpha side g, v_c) for alpha < 1, and whether this contact is a hop
    J, gout, hop, not_approaching = contact_impulse(g, side, lam, fp[P_ALPHA], vc, m, inertia)
    if not_approaching:
        acc[A_NOTAPP] += 1.0
    fs[S_VX] += J * nx
    fs[S_VY] += J * ny
    fs[S_OM] += lam * J / inertia
    fpt[i, PVX] -= J * nx / m
    fpt[i, PVY] -= J * ny / m
    # collisions are counted apart from the regularised hops of a sustained contact
    if hop:
        acc[A_REG] += 1.0
    else:
        acc[A_COLL] += 1.0
        if ipt[i, HIT] != 0:
            acc[A_RECOLL] += 1.0
    ipt[i, HIT] = 1
    if ipt[i, CONT] != 0:
        acc[A_CONTACT] += t - fpt[i, PTC]
    fpt[i, PTC] = t
    ipt[i, CONT] = 1 if gout <= vc else 0


@_jit
def run_events(fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, nact_arr, rng,
               hist, hmom, bath, bathx, reem, target, t_stop, max_events):
    """Run the event loop until ``target`` more needle collisions (or time t_stop, in the
    absolute time of the run). Returns 0 (target reached), 1 (t_stop reached) or -1
    (event budget exhausted)."""
    nact = nact_arr[0]
    start = acc[A_COLL]
    events = 0
    hist_on = ip[I_HIST] != 0
    bath_on = ip[I_BATH] != 0
    thermal = ip[I_WALLS] == 0
    hb = fp[P_HALFBOX]
    m = fp[P_M]
    sig = math.sqrt(fp[P_T] / m)
    status = 0
    while True:
        tstop = t_stop - fs[S_ORIGIN]
        te = hkey[0]
        tg = fs[S_TCONF]
        if fs[S_TEXC] < tg:
            tg = fs[S_TEXC]
        if hist_on and fs[S_TSAMP] < tg:
            tg = fs[S_TSAMP]
        if bath_on and fs[S_TBATH] < tg:
            tg = fs[S_TBATH]
        if tstop < tg:
            tg = tstop
        if tg <= te:
            if tg == tstop:
                fs[S_T] = tstop
                status = 1
                break
            if hist_on and tg == fs[S_TSAMP]:
                _hist_sample(tg, fs, fp, ip, acc, hist, hmom)
                fs[S_TSAMP] += fp[P_DTS]
            elif bath_on and tg == fs[S_TBATH]:
                _bath_sample(tg, fs, fp, ip, acc, fpt, bath, bathx)
                fs[S_TBATH] += fp[P_DTB]
            elif tg == fs[S_TEXC]:
                fs[S_T] = tg
                replan(tg, fs, fp, acc, fpt, ipt, hkey, hid, hpos)
            else:
                fs[S_T] = tg
                recentre(tg, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, rng)
            continue
        events += 1
        if events > max_events:
            status = -1
            break
        i = hid[0]
        t = te
        fs[S_T] = t
        ev = ipt[i, EVT]
        _advance_point(i, t, fpt)
        if ev == EV_WALL:
            acc[A_WALLS] += 1.0
            vx0 = fpt[i, PVX]
            vy0 = fpt[i, PVY]
            wid = ipt[i, WALLID]
            if wid == 0:
                s = 1.0 if vx0 > 0.0 else -1.0
                fpt[i, PX] = s * hb
                if fpt[i, PY] > hb:
                    fpt[i, PY] = hb
                elif fpt[i, PY] < -hb:
                    fpt[i, PY] = -hb
            else:
                s = 1.0 if vy0 > 0.0 else -1.0
                fpt[i, PY] = s * hb
                if fpt[i, PX] > hb:
                    fpt[i, PX] = hb
                elif fpt[i, PX] < -hb:
                    fpt[i, PX] = -hb
            if thermal:
                # flux-weighted inward normal component, Gaussian tangential component
                vn = sig * math.sqrt(-2.0 * math.log(rand_open(rng)))
                vt = sig * rand_normal(rng)
                k = int(acc[A_REEMN])
                if k < reem.shape[0]:
                    reem[k, 0] = vn
                    reem[k, 1] = vt
                    acc[A_REEMN] += 1.0
                if wid == 0:
                    fpt[i, PVX] = -s * vn
                    fpt[i, PVY] = vt
                else:
                    fpt[i, PVY] = -s * vn
                    fpt[i, PVX] = vt
            else:
                if wid == 0:
                    fpt[i, PVX] = -vx0
                else:
                    fpt[i, PVY] = -vy0
            acc[A_PXW] += m * (fpt[i, PVX] - vx0)
            acc[A_PYW] += m * (fpt[i, PVY] - vy0)
            acc[A_EWALL] += 0.5 * m * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2 - vx0 * vx0 - vy0 * vy0)
            ipt[i, HIT] = 0
            ipt[i, CONT] = 0
            _set_wall(i, t, fp, fpt, ipt)
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_WAKE:
            acc[A_WAKES] += 1.0
            xn, yn, th = _needle_at(fs, t)
            dx = fpt[i, PX] - xn
            dy = fpt[i, PY] - yn
            ra = fp[P_RACT]
            if dx * dx + dy * dy < ra * ra:
                ipt[i, ACT] = 1
                ipt[i, IND] = 0
                nact = _activate(i, alist, apos, nact)
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_DEACT:
            ipt[i, ACT] = 0
            ipt[i, IND] = 0
            ipt[i, CONT] = 0
            nact = _deactivate(i, alist, apos, nact)
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_ENTER:
            acc[A_ENTER] += 1.0
            enter_disk(i, t, fs, fpt, ipt)
            ipt[i, IND] = 1
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_EXIT:
            ipt[i, IND] = 0
            ipt[i, CONT] = 0
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_RESCAN:
            acc[A_RESCAN] += 1.0
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_CONTACT:
            _collide(i, t, fs, fp, acc, fpt, ipt)
            _set_wall(i, t, fp, fpt, ipt)
            _conf_time(t, fs, fp)
            _exc_time(fs, fp)
            if ipt[i, ACT] == 0:
                schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
            # the needle's velocity changed: every active point is re-examined
            for k in range(nact):
                schedule(alist[k], t, fs, fp, fpt, ipt, hkey, hid, hpos)
            if t > fp[P_REBASE]:
                rebase(t, fs, fpt, hkey)
            if acc[A_COLL] - start >= target:
                status = 0
                break
        else:
            acc[A_ANOM] += 1.0
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    acc[A_EVENTS] += events
    nact_arr[0] = nact
    return status


@_jit
def init_state(fs, fp, ip, fpt, ipt, hkey, hid, hpos, alist, apos, nact_arr, rng):
    """Equilibrium start: points uniform in the window with Maxwellian velocities, needle
    at the centre with a Maxwellian velocity and angular velocity at the bath temperature."""
    hb = fp[P_HALFBOX]
    n = fpt.shape[0]
    T = fp[P_T]
    fs[S_X] = 0.0
    fs[S_Y] = 0.0
    fs[S_VX] = math.sqrt(T) * rand_normal(rng)
    fs[S_VY] = math.sqrt(T) * rand_normal(rng)
    fs[S_TH] = 2.0 * math.pi * rand_open(rng)
    fs[S_OM] = math.sqrt(T / fp[P_I]) * rand_normal(rng)
    fs[S_TN] = 0.0
    fs[S_T] = 0.0
    fs[S_ORIGIN] = 0.0
    fs[S_CAP] = fp[P_CAP0] * math.sqrt(T)
    fs[S_EXC] = 0.0
    fs[S_TSAMP] = 0.0
    fs[S_TBATH] = 0.0
    nact = 0
    cs = math.cos(fs[S_TH])
    sn = math.sin(fs[S_TH])
    for i in range(n):
        fpt[i, PX] = hb * (2.0 * rand_open(rng) - 1.0)
        fpt[i, PY] = hb * (2.0 * rand_open(rng) - 1.0)
        _maxwell(i, fp, fpt, rng)
        fpt[i, PT] = 0.0
        fpt[i, PTC] = 0.0
        for k in range(NPI):
            ipt[i, k] = 0
        apos[i] = -1
        r2 = fpt[i, PX] ** 2 + fpt[i, PY] ** 2
        if r2 < fp[P_RACT] ** 2:
            ipt[i, ACT] = 1
            nact = _activate(i, alist, apos, nact)
            if r2 < fp[P_HALF] ** 2:
                ipt[i, IND] = 1
                d = fpt[i, PY] * cs - fpt[i, PX] * sn
                ipt[i, SIDE] = 1 if d > 0.0 else -1
    nact_arr[0] = nact
    for i in range(n):
        hkey[i] = INF
        hid[i] = i
        hpos[i] = i
    _conf_time(0.0, fs, fp)
    replan_all(0.0, fs, fp, fpt, ipt, hkey, hid, hpos)
    _exc_time(fs, fp)
