"""The implicit far bath of the MD, the *needle-disk bath* (numba): only the bath points
that are inside the needle's disk, or have touched the needle, are simulated.

Private module; the event loop is ``_events.run``. The model is the explicit window's: an
infinite bath of non-interacting points at density n, Maxwellian at T, thermalised at the
wall of a square window of side B that is re-centred on the needle when the needle centre
leaves the confinement square |X - c|_inf <= W = B/4 (``_schedule.conf_time``); at a
re-centring the points outside the new window are re-emitted. Every point that has touched
the needle is followed until the window's wall thermalises it.

Lines. A bath point that has not touched the needle moves on a straight line from its
*emission*: the time t_e at which it crossed into the window current at that time, or was
placed in the newly covered part of the window at a re-centring (it was outside the old
one), or t = 0 (the initial bath). A line is *present* at t iff the two-body motion of a
point on it with the needle's actual past flights has no contact in [t_e, t]. The present
lines that never touched the needle are, given the needle's history, a Poisson field of
the equilibrium intensity restricted to present lines, so they need not be simulated until
they enter the needle's disk |r - X| < L/2 (which moves with the needle):

* *fresh entries* (``fresh_entry``, the global event S_TENTRY): points cross into the disk
  at the rate n L |u - V| phi(u) d^2u, impact parameter uniform
  (``needlebath._arrivals``); the wait and the velocity are drawn at every change of the
  needle's velocity (``draw_entry``). An entry is put through the *backward check*
  (``line_touched``): if the line would have touched the needle since its emission, it was
  scattered (it is represented by a touched point on another line, or has been
  thermalised) and the entry is rejected; otherwise the point is tracked from its entry;
* tracked points (TRACKED slots): every point inside the disk, and every point that has
  touched the needle since its emission (``HIT``), with the explicit mode's machinery
  (``_schedule``: active zone, wake-ups, contacts); a touched point is deleted at the wall
  of the current window (the wall re-emits a fresh line) or at a re-centring that leaves
  it outside the new window (``recentre``), as the explicit window re-emits it;
* an untouched point that leaves the disk is forgotten (deleted): its line is present and
  the fresh-entry process gives its later entries.

The *overlap-only MD* (I_RETURNS = 0) drops the needle's memory of the bath: every point is
forgotten when it leaves the disk, touched or not, and every fresh entry is accepted
unchecked, so each arrival is a fresh equilibrium one, as in the encounter limit, while
several points can be inside the disk at once (overlapping encounters). The bath outside
the disk is then the equilibrium one (the profile's Monte Carlo keeps every candidate).

The backward check needs the windows (``epochs``: centre and start time of each of the
last EPOCHS) and the needle's free flights (``flights``: start time, centre, velocity,
angle and angular velocity, ``push_flight`` at every velocity change). Within one flight
the line's motion relative to the needle centre is straight, so its passages through the
disk are chords; on each the shared first-contact search
(``needlebath._contact.first_contact``) runs with the side read at the passage's entry
(``entry_side``), which persists across the flights a passage spans.

The ring of flights covers a time, not a count: it keeps every flight younger than the
horizon S_HORIZON, HORIZON_MARGIN times the longest look-back a fresh entry's check has
needed so far (at least HORIZON_MARGIN window diagonals crossed at the thermal speed), and
the event loop stops for the Replica to double the ring (``ring_short``) before a push
would drop a younger one. Every hop of a sustained contact is a flight, so at small alpha
and high density the ring grows to some 10^5 flights. An entry whose check needs an older
window or flight than the rings keep is accepted and counted (A_LOOKBACK): with the
horizon, only a line HORIZON_MARGIN times older than any before it can be.

Free slots (FREE) are keyed +inf in the heap; ``freel`` holds the stack of free slots and
the list of live ones, so the O(N) passes visit the tracked points only. The bath profile
counts the tracked points and integrates the untracked present lines by Monte Carlo with
the same check (``sample_bath``).
"""

from __future__ import annotations

import math

from needlebath._arrivals import entry_point, mean_speed, next_entry
from needlebath._contact import entry_side, first_contact
from needlebath._numba import jit
from needlebath._rng import normal_box_muller as rand_normal
from needlebath._rng import uniform, uniform_open as rand_open

from ._heap import heap_update
from ._layout import (ACT, A_ANOM, A_BATHN, A_FORGET, A_FRESH, A_FRESHREJ, A_LOOKBACK, A_RECDEL,
                      A_RECENTRE, A_TRACE, C_NACT, C_NEPOCH, C_NFLIGHT, C_NFREE, C_NLIVE, EPOCHS,
                      EP_T0, EP_X, EP_Y, EVT, EV_NONE, EV_WALL, FBLOCK, FSUPER, C_FLOLD, FL_BX0,
                      FL_SX0, FL_OM, FL_T0, FL_TH, FL_VX, FL_VY, FL_X, FL_Y, FREE, F_FREE,
                      F_LIVE, F_LPOS, HIT, IND, I_NRB, I_RETURNS, KIND, NPI, PT, PTC, PTW, PVX, PVY, PX, PY, P_DENS, P_EPS, P_HALF, P_HALFBOX, P_M,
                      P_NMC, P_RMAX, P_T, S_EUX, S_EUY, S_EXC, S_OM, S_ORIGIN, S_SHIFTX, S_SHIFTY,
                      S_HORIZON, S_T, S_TENTRY, S_TH, S_TN, S_VX, S_VY, S_X, S_Y, TRACKED)
from ._schedule import (activate, advance_point, conf_time, deactivate, disk_entered, exc_time,
                        needle_at, place_at_start, schedule, set_wall)

INF = math.inf
#: The ring of flights keeps HORIZON_MARGIN times the longest look-back a fresh entry's
#: check has needed: a check fails to be exact only if its line is that many times older
#: than any before it. (Defined here, not in ``_layout``: numba renews a cached kernel only
#: when its own file changes.)
HORIZON_MARGIN = 4.0

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


# ---- slots --------------------------------------------------------------------------------
@_jit
def new_point(x, y, vx, vy, t, fp, acc, fpt, ipt, cnt, freel):
    """A tracked point at (x, y) with velocity (vx, vy) at time t in a free slot (all
    flags cleared, its wall time set); returns the slot, or -1 if none is free (an
    anomaly)."""
    nf = cnt[C_NFREE]
    if nf == 0:
        acc[A_ANOM] += 1.0
        return -1
    i = freel[nf - 1, F_FREE]
    cnt[C_NFREE] = nf - 1
    nl = cnt[C_NLIVE]
    freel[nl, F_LIVE] = i
    freel[i, F_LPOS] = nl
    cnt[C_NLIVE] = nl + 1
    fpt[i, PX] = x
    fpt[i, PY] = y
    fpt[i, PVX] = vx
    fpt[i, PVY] = vy
    fpt[i, PT] = t
    fpt[i, PTC] = t
    for k in range(NPI):
        ipt[i, k] = 0
    ipt[i, KIND] = TRACKED
    set_wall(i, t, fp, fpt, ipt)
    return i


@_jit
def delete(i, ipt, hkey, hid, hpos, alist, apos, cnt, freel):
    """Free slot i (its point joins the implicit bath), out of the active list."""
    if ipt[i, ACT] != 0:
        cnt[C_NACT] = deactivate(i, alist, apos, cnt[C_NACT])
    ipt[i, KIND] = FREE
    ipt[i, ACT] = 0
    ipt[i, IND] = 0
    ipt[i, EVT] = EV_NONE
    freel[cnt[C_NFREE], F_FREE] = i
    cnt[C_NFREE] += 1
    nl = cnt[C_NLIVE] - 1
    m = freel[i, F_LPOS]
    last = freel[nl, F_LIVE]
    freel[m, F_LIVE] = last
    freel[last, F_LPOS] = m
    freel[i, F_LPOS] = -1
    cnt[C_NLIVE] = nl
    heap_update(hkey, hid, hpos, i, INF)


@_inline
def reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel):
    """Every tracked point moved to t and its next event planned anew."""
    for m in range(cnt[C_NLIVE]):
        i = freel[m, F_LIVE]
        advance_point(i, t, fpt)
        schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)


# ---- the rings of windows and flights -----------------------------------------------------
@_inline
def push_epoch(t, fs, cnt, epochs):
    """A new window from time t (loop time): its absolute centre and start time."""
    k = cnt[C_NEPOCH] % EPOCHS
    epochs[k, EP_X] = fs[S_SHIFTX]
    epochs[k, EP_Y] = fs[S_SHIFTY]
    epochs[k, EP_T0] = t + fs[S_ORIGIN]
    cnt[C_NEPOCH] += 1


@_inline
def _box_add(flights, r, c, x, y):
    """Widen the bounding box in columns c .. c + 3 (x0, x1, y0, y1: FL_BX0 of a block,
    FL_SX0 of a superblock) of row r to hold (x, y)."""
    flights[r, c] = min(flights[r, c], x)
    flights[r, c + 1] = max(flights[r, c + 1], x)
    flights[r, c + 2] = min(flights[r, c + 2], y)
    flights[r, c + 3] = max(flights[r, c + 3], y)


@_inline
def _box_push(flights, j, mask, size, c, x, y):
    """Flight j starts at (x, y): the box (columns c .. c + 3) of its group of ``size``
    flights (a block or a superblock, held in the group's first flight) holds it, and so
    does the previous group's if j starts a group (it ends that group's last flight)."""
    if j % size == 0:
        k = j & mask
        flights[k, c] = x
        flights[k, c + 1] = x
        flights[k, c + 2] = y
        flights[k, c + 3] = y
        if j > 0:
            _box_add(flights, (j - size) & mask, c, x, y)
    else:
        _box_add(flights, (j - j % size) & mask, c, x, y)


@_jit
def push_flight(t, fs, cnt, flights):
    """A new needle flight from time t (the needle state in fs holds at t): absolute start
    time and centre, velocity, angle and angular velocity. The needle centre is straight
    within a flight, so the bounding box of its flights' end points holds its whole path:
    the start of flight j ends flight j - 1, and both blocks' boxes hold it (and both
    superblocks' boxes, FSUPER blocks each). The ring's
    size F = flights.shape[0] (a power of two): flight j is row j % F, and the oldest it
    holds (C_FLOLD) moves on when the push overwrites it."""
    j = cnt[C_NFLIGHT]
    mask = flights.shape[0] - 1
    k = j & mask
    x = fs[S_X] + fs[S_SHIFTX]
    y = fs[S_Y] + fs[S_SHIFTY]
    flights[k, FL_T0] = t + fs[S_ORIGIN]
    flights[k, FL_X] = x
    flights[k, FL_Y] = y
    flights[k, FL_VX] = fs[S_VX]
    flights[k, FL_VY] = fs[S_VY]
    flights[k, FL_TH] = fs[S_TH]
    flights[k, FL_OM] = fs[S_OM]
    _box_push(flights, j, mask, FBLOCK, FL_BX0, x, y)
    _box_push(flights, j, mask, FBLOCK * FSUPER, FL_SX0, x, y)
    cnt[C_NFLIGHT] = j + 1
    cnt[C_FLOLD] = max(cnt[C_FLOLD], j - mask)


@_inline
def ring_short(fs, cnt, flights):
    """Whether the next flight pushed would drop one that started less than S_HORIZON
    before now (the Replica then doubles the ring): the ring is full and its second oldest
    flight (the oldest once the push has dropped the first) starts after now - S_HORIZON."""
    mask = flights.shape[0] - 1
    drop = cnt[C_NFLIGHT] - mask - 1  # the flight the next push overwrites
    if drop < cnt[C_FLOLD]:
        return False
    return flights[(drop + 1) & mask, FL_T0] > fs[S_T] + fs[S_ORIGIN] - fs[S_HORIZON]


# ---- the backward check -------------------------------------------------------------------
@_inline
def _slab_entry(q, v, ta, hb):
    """Latest time before which the coordinate q + v (tau - ta), inside (-hb, hb) at ta,
    was outside that interval (-inf if v = 0)."""
    if v > 0.0:
        return ta + (-hb - q) / v
    if v < 0.0:
        return ta + (hb - q) / v
    return -INF


@_jit
def emission_time(xa, ya, ux, uy, ta, cnt, epochs, hb):
    """Emission time t_e (absolute) of the line through the absolute position (xa, ya) at
    absolute time ta with velocity (ux, uy), inside the current window at ta, and whether
    the trace needed a window older than the ring keeps (t_e is then that window's start).

    Per window k, holding over [T_k, T_k+1): the line entered the square of half-side hb
    around c_k at tin; if tin > T_k that is t_e; else, at T_k, the line was placed in the
    window by the re-centring (t_e = T_k) unless it was inside the previous window then,
    and the trace goes on there. The first window starts at t = 0 (the initial bath)."""
    e = cnt[C_NEPOCH] - 1
    oldest = max(0, cnt[C_NEPOCH] - EPOCHS)
    while True:
        k = e % EPOCHS
        cx = epochs[k, EP_X]
        cy = epochs[k, EP_Y]
        T0 = epochs[k, EP_T0]
        tin = max(_slab_entry(xa - cx, ux, ta, hb), _slab_entry(ya - cy, uy, ta, hb))
        if tin > T0 or e == 0:
            return max(tin, T0), False
        if e == oldest:
            return T0, True
        kp = (e - 1) % EPOCHS
        px = xa + ux * (T0 - ta) - epochs[kp, EP_X]
        py = ya + uy * (T0 - ta) - epochs[kp, EP_Y]
        if abs(px) >= hb or abs(py) >= hb:
            return T0, False
        e -= 1


@_inline
def _relative(xa, ya, ux, uy, ta, flights, r):
    """The line relative to the needle centre at the start T0 of flight row r: position,
    relative velocity, and the chord (s1, s2) (absolute times) of the disk of radius 1/2
    it crosses in that flight's straight relative motion ((inf, inf) if none)."""
    T0 = flights[r, FL_T0]
    px = xa + ux * (T0 - ta) - flights[r, FL_X]
    py = ya + uy * (T0 - ta) - flights[r, FL_Y]
    wx = ux - flights[r, FL_VX]
    wy = uy - flights[r, FL_VY]
    A = wx * wx + wy * wy
    b = px * wx + py * wy
    c = px * px + py * py - 0.25
    disc = b * b - A * c
    if A == 0.0:
        if c < 0.0:
            return T0, px, py, wx, wy, -INF, INF
        return T0, px, py, wx, wy, INF, INF
    if disc <= 0.0:
        return T0, px, py, wx, wy, INF, INF
    sq = math.sqrt(disc)
    return T0, px, py, wx, wy, T0 + (-b - sq) / A, T0 + (-b + sq) / A


@_inline
def _box_missed(xa, ya, ux, uy, ta, lo, hi, flights, r, c, half):
    """Whether the line stays outside the bounding box in columns c .. c + 3 of row r (a
    block's, FL_BX0, or a superblock's, FL_SX0), widened by half, over the absolute times
    [lo, hi] (slab test)."""
    for k in range(2):
        q = xa if k == 0 else ya
        v = ux if k == 0 else uy
        b0 = flights[r, c + 2 * k] - half
        b1 = flights[r, c + 2 * k + 1] + half
        # q(tau) = q + v (tau - ta) in (b0, b1)
        if v == 0.0:
            if q <= b0 or q >= b1:
                return True
        else:
            s0 = ta + (b0 - q) / v
            s1 = ta + (b1 - q) / v
            if s0 > s1:
                s0, s1 = s1, s0
            lo = max(lo, s0)
            hi = min(hi, s1)
    return not lo < hi


@_jit
def _passage_touches(xa, ya, ux, uy, ta, ts, j0, j1, tend1, flights, half, eps):
    """Whether the passage of the line through the disk that starts at ts (absolute) in
    flight j0 and lasts to at most tend1 in flight j1 >= j0 has a contact: the side is
    read at its start (``entry_side``) and kept; the first-contact search runs on each
    flight's chord (resumed when suspended)."""
    side = 0.0
    mask = flights.shape[0] - 1
    for j in range(j0, j1 + 1):
        r = j & mask
        T0, px, py, wx, wy, s1, s2 = _relative(xa, ya, ux, uy, ta, flights, r)
        tnext = tend1 if j == j1 else flights[(j + 1) & mask, FL_T0]
        lo = max(s1, T0)
        if j == j0:
            lo = max(lo, ts)
        hi = min(s2, tnext)
        th = flights[r, FL_TH]
        om = flights[r, FL_OM]
        if j == j0:
            a = th + om * (lo - T0)
            side = float(entry_side(px + wx * (lo - T0), py + wy * (lo - T0), wx, wy,
                                    math.cos(a), math.sin(a), om))
        if not hi > lo:
            continue
        tt = lo - T0
        while True:
            tc, status = first_contact(px, py, wx, wy, th, om, side, tt, hi - T0, half, eps)
            if status == 1:
                return True
            if status != 2:
                break
            tt = tc
    return False


@_jit
def line_touched(x, y, ux, uy, t, current, fs, fp, acc, cnt, epochs, flights):
    """Whether the line through (x, y) (window coordinates) at time t with velocity
    (ux, uy) has touched the needle since its emission (``emission_time``): the backward
    check of the module docstring, over the needle's flights that overlap [t_e, t), the
    current one included only if ``current`` (a fresh entry crosses into the disk at t, so
    in the current flight its line was outside the disk before). Returns (touched,
    flights examined, lookback, reach) where lookback says that older windows or flights
    than the rings keep were needed (the line is then taken as untouched there) and reach
    is the earliest absolute time the answer needed: t_e if untouched, the start of the
    flight of the touching passage otherwise."""
    ta = t + fs[S_ORIGIN]
    xa = x + fs[S_SHIFTX]
    ya = y + fs[S_SHIFTY]
    te, lookback = emission_time(xa, ya, ux, uy, ta, cnt, epochs, fp[P_HALFBOX])
    half = fp[P_HALF]
    eps = fp[P_EPS]
    nf = cnt[C_NFLIGHT]
    oldest = cnt[C_FLOLD]
    mask = flights.shape[0] - 1
    j = nf - 1
    tend = ta
    if not current:
        tend = flights[j & mask, FL_T0]
        j -= 1
    jlast = -1  # the latest flight of a passage being traced back to its start
    tlast = 0.0
    examined = 0
    while j >= 0 and tend > te:
        if j < oldest:
            lookback = True
            break
        if jlast < 0 and j % FBLOCK == FBLOCK - 1 and j < nf - 1:
            # a whole superblock, or block, of ended flights: skipped if the line never comes
            # near it
            skipped = False
            for size, c in ((FBLOCK * FSUPER, FL_SX0), (FBLOCK, FL_BX0)):
                if j % size == size - 1:
                    j0 = j - size + 1
                    r0 = j0 & mask
                    if j0 >= oldest and _box_missed(xa, ya, ux, uy, ta, max(flights[r0, FL_T0], te),
                                                    tend, flights, r0, c, half):
                        examined += 1
                        tend = flights[r0, FL_T0]
                        j = j0 - 1
                        skipped = True
                        break
            if skipped:
                continue
        r = j & mask
        T0, px, py, wx, wy, s1, s2 = _relative(xa, ya, ux, uy, ta, flights, r)
        examined += 1
        a = max(T0, te)
        if max(s1, a) < min(s2, tend):
            if jlast < 0:
                jlast = j
                tlast = tend
            if s1 >= a or T0 <= te:  # the passage starts in this flight
                if _passage_touches(xa, ya, ux, uy, ta, max(s1, a), j, jlast, tlast, flights,
                                    half, eps):
                    return True, examined, lookback, T0
                jlast = -1
        elif jlast >= 0:  # roundoff at a flight boundary: the passage starts at flight j + 1
            if _passage_touches(xa, ya, ux, uy, ta, tend, j + 1, jlast, tlast, flights, half, eps):
                return True, examined, lookback, tend
            jlast = -1
        tend = T0
        j -= 1
    if jlast >= 0:
        if _passage_touches(xa, ya, ux, uy, ta, max(tend, te), j + 1, jlast, tlast, flights,
                            half, eps):
            return True, examined, lookback, tend
    return False, examined, lookback, te


# ---- fresh entries ------------------------------------------------------------------------
@_jit
def draw_entry(t, fs, fp, acc, rng):
    """The next fresh entry after time t for the needle's current velocity
    (``needlebath._arrivals.next_entry``): S_TENTRY and the point's velocity S_EUX, S_EUY."""
    sd = math.sqrt(fp[P_T] / fp[P_M])
    wait, ux, uy, cand = next_entry(fs[S_VX], fs[S_VY], fp[P_DENS], sd, mean_speed(sd), rng)
    if cand < 0 or not wait < INF:
        acc[A_ANOM] += 1.0
        fs[S_TENTRY] = INF
        return
    fs[S_TENTRY] = t + wait
    fs[S_EUX] = ux
    fs[S_EUY] = uy


@_jit
def fresh_entry(t, fs, fp, ip, acc, cnt, epochs, flights, rng):
    """A fresh point crosses into the needle's disk at time t with the velocity drawn by
    ``draw_entry``, at an impact parameter uniform across the diameter (from ``rng``, the
    dynamics' stream); it is to be tracked from here (``track_entry``) unless the backward
    check says its line touched the needle since its emission (the overlap-only MD,
    I_RETURNS = 0, does not check). The horizon S_HORIZON of the ring of flights follows
    the look-back the check needed. Returns the entry point (x, y) (window coordinates),
    its velocity (ux, uy) and whether the line had touched the needle (rejected)."""
    xn, yn, th = needle_at(fs, t)
    ux = fs[S_EUX]
    uy = fs[S_EUY]
    half = fp[P_HALF]
    b = 2.0 * half * (uniform(rng) - 0.5)
    ex, ey = entry_point(ux - fs[S_VX], uy - fs[S_VY], b, half)
    x = xn + ex
    y = yn + ey
    acc[A_FRESH] += 1.0
    touched = False
    if ip[I_RETURNS] != 0:
        touched, examined, lookback, reach = line_touched(x, y, ux, uy, t, False, fs, fp, acc,
                                                          cnt, epochs, flights)
        acc[A_TRACE] += examined
        fs[S_HORIZON] = max(fs[S_HORIZON], HORIZON_MARGIN * (t + fs[S_ORIGIN] - reach))
        if lookback:
            acc[A_LOOKBACK] += 1.0
    if touched:
        acc[A_FRESHREJ] += 1.0
    return x, y, ux, uy, touched


@_jit
def track_entry(x, y, ux, uy, t, fs, fp, acc, cnt, fpt, ipt, alist, apos, freel):
    """The fresh point at (x, y) with velocity (ux, uy) that crosses into the disk at time
    t tracked from here, inside the disk and active; returns its slot (-1 if none is free,
    an anomaly). The caller plans its next event."""
    i = new_point(x, y, ux, uy, t, fp, acc, fpt, ipt, cnt, freel)
    if i >= 0:
        ipt[i, ACT] = 1
        cnt[C_NACT] = activate(i, alist, apos, cnt[C_NACT])
        disk_entered(i, t, fs, fp, acc, fpt, ipt, cnt)
    return i


@_inline
def forget(i, ip, acc, ipt, hkey, hid, hpos, alist, apos, cnt, freel):
    """Point i has left the disk: deleted if it has not touched the needle since its
    emission (its line is present, and the fresh entries give its later entries), or
    whatever it did in the overlap-only MD (I_RETURNS = 0); returns whether it was."""
    if ipt[i, HIT] != 0 and ip[I_RETURNS] != 0:
        return False
    acc[A_FORGET] += 1.0
    delete(i, ipt, hkey, hid, hpos, alist, apos, cnt, freel)
    return True


# ---- the start, re-centrings, origins -----------------------------------------------------
@_inline
def init_points(fs, fp, acc, cnt, points, disk, rng):
    """Equilibrium start of the tracked bath: a Poisson sample of mean n pi (L/2)^2 points
    uniform in the needle's disk with Maxwellian velocities (the rest of the bath is
    implicit and at equilibrium), the needle at the window centre with angle S_TH; the
    first window and flight start, the first fresh entry is drawn (before the points)."""
    fpt, ipt, alist, apos = points
    freel, epochs, flights = disk
    n = fpt.shape[0]
    for i in range(n):
        apos[i] = -1
        for k in range(NPI):
            ipt[i, k] = 0
        freel[i, F_FREE] = n - 1 - i
        freel[i, F_LPOS] = -1
    cnt[C_NFREE] = n
    cnt[C_NLIVE] = 0
    cnt[C_NACT] = 0
    cnt[C_NEPOCH] = 0
    cnt[C_NFLIGHT] = 0
    cnt[C_FLOLD] = 0
    # until the checks have measured their look-back: HORIZON_MARGIN times a window diagonal
    # crossed at the thermal speed per component
    fs[S_HORIZON] = HORIZON_MARGIN * 2.0 * math.sqrt(2.0) * fp[P_HALFBOX] / math.sqrt(fp[P_T] / fp[P_M])
    push_epoch(0.0, fs, cnt, epochs)
    push_flight(0.0, fs, cnt, flights)
    draw_entry(0.0, fs, fp, acc, rng)
    sig = math.sqrt(fp[P_T] / fp[P_M])
    half = fp[P_HALF]
    cs = math.cos(fs[S_TH])
    sn = math.sin(fs[S_TH])
    npois = poisson(fp[P_DENS] * math.pi * half * half, rng)
    for _ in range(npois):
        rr = half * math.sqrt(rand_open(rng))
        ph = 2.0 * math.pi * rand_open(rng)
        x = rr * math.cos(ph)
        y = rr * math.sin(ph)
        i = new_point(x, y, sig * rand_normal(rng), sig * rand_normal(rng), 0.0, fp, acc, fpt,
                      ipt, cnt, freel)
        if i >= 0:
            place_at_start(i, x, y, cs, sn, fp, ipt, alist, apos, cnt)


@_jit
def poisson(lam, rng):
    """Poisson variate (product of uniforms, in pieces of mean <= 30 so that exp(-lam)
    stays representable)."""
    total = 0
    while lam > 0.0:
        piece = min(lam, 30.0)
        lam -= piece
        L = math.exp(-piece)
        k = 0
        p = rand_open(rng)
        while p > L:
            k += 1
            p *= rand_open(rng)
        total += k
    return total


@_inline
def recentre(t, fs, fp, acc, cnt, points, heap, disk):
    """Move the window (and the origin of coordinates) onto the needle centre at time t: a
    new window in the ring; tracked points outside it are deleted (the explicit window
    re-emits them into the newly covered strip with fresh velocities: a fresh line, which
    the implicit bath holds), the others get their wall in the new window.

    Coordinates are shifted where they are held (the needle at S_TN, each point at its
    PT), so nothing is advanced. A point's events relative to the needle stand; it is
    planned anew if its wall time now comes before its planned event, or if it is inactive
    (the wake-up test's square moved; the excess displacement then restarts)."""
    fpt, ipt, alist, apos = points
    hkey, hid, hpos = heap
    freel = disk.slots
    epochs = disk.epochs
    dt = t - fs[S_TN]
    sx = fs[S_X] + fs[S_VX] * dt
    sy = fs[S_Y] + fs[S_VY] * dt
    fs[S_X] -= sx
    fs[S_Y] -= sy
    fs[S_SHIFTX] += sx
    fs[S_SHIFTY] += sy
    push_epoch(t, fs, cnt, epochs)
    hb = fp[P_HALFBOX]
    m = 0
    while m < cnt[C_NLIVE]:
        i = freel[m, F_LIVE]
        fpt[i, PX] -= sx
        fpt[i, PY] -= sy
        tau = t - fpt[i, PT]
        if (abs(fpt[i, PX] + fpt[i, PVX] * tau) >= hb
                or abs(fpt[i, PY] + fpt[i, PVY] * tau) >= hb):
            acc[A_RECDEL] += 1.0
            delete(i, ipt, hkey, hid, hpos, alist, apos, cnt, freel)
            continue  # the live list's last slot moved to position m
        set_wall(i, fpt[i, PT], fp, fpt, ipt)
        if ipt[i, ACT] == 0 or ipt[i, EVT] == EV_WALL or fpt[i, PTW] < hkey[hpos[i]]:
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        m += 1
    acc[A_RECENTRE] += 1.0
    conf_time(fs, fp)
    fs[S_EXC] = 0.0
    exc_time(fs, fp)


@_inline
def rebase(t0, fs):
    """The implicit far bath's own times after ``_schedule.rebase`` shifted the origin of
    time to t0: the next fresh entry (the rings hold absolute times)."""
    fs[S_TENTRY] -= t0


# ---- the bath profile ---------------------------------------------------------------------
@_jit
def sample_bath(tb, fs, fp, ip, acc, cnt, fpt, disk, samples, rng_mc):
    """One sample at time tb of the bath around the needle over whole annuli r < P_RMAX
    (``samples.radial[k]``: points and their kinetic energy in annulus k; ``samples.area[k]``
    gains its area).

    The tracked points are counted. The rest of the bath is the untracked present lines
    outside the needle's disk (inside it every point is tracked), whose density at (x, u)
    is n phi(u) when ``line_touched`` (the current flight included) says the line has not
    touched the needle since its emission, 0 otherwise: it is integrated by Monte Carlo,
    P_NMC candidates uniform in the disk r < P_RMAX around the needle with Maxwellian
    velocities, each one outside the needle's disk that the check keeps standing for
    n pi P_RMAX^2 / P_NMC points (unbiased; its own stream ``rng_mc``, so the dynamics does
    not depend on whether the profile is sampled). In the overlap-only MD every line is
    present (no candidate is checked).
    """
    freel, epochs, flights = disk
    bath = samples.radial
    barea = samples.area
    xn, yn, th = needle_at(fs, tb)
    nr = ip[I_NRB]
    rmax = fp[P_RMAX]
    m = fp[P_M]
    for j in range(cnt[C_NLIVE]):
        i = freel[j, F_LIVE]
        dt = tb - fpt[i, PT]
        x = fpt[i, PX] + fpt[i, PVX] * dt
        y = fpt[i, PY] + fpt[i, PVY] * dt
        r = math.sqrt((x - xn) ** 2 + (y - yn) ** 2)
        if r < rmax:
            k = int(r / rmax * nr)
            bath[k, 0] += 1.0
            bath[k, 1] += 0.5 * m * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2)
    half = fp[P_HALF]
    nmc = int(fp[P_NMC])
    w = fp[P_DENS] * math.pi * rmax * rmax / nmc
    sig = math.sqrt(fp[P_T] / m)
    for _ in range(nmc):
        r = rmax * math.sqrt(rand_open(rng_mc))
        ph = 2.0 * math.pi * rand_open(rng_mc)
        vx = sig * rand_normal(rng_mc)
        vy = sig * rand_normal(rng_mc)
        if r < half:
            continue
        x = xn + r * math.cos(ph)
        y = yn + r * math.sin(ph)
        touched = False
        if ip[I_RETURNS] != 0:
            touched, examined, lookback, reach = line_touched(x, y, vx, vy, tb, True, fs, fp,
                                                              acc, cnt, epochs, flights)
        if not touched:
            k = int(r / rmax * nr)
            bath[k, 0] += w
            bath[k, 1] += w * 0.5 * m * (vx * vx + vy * vy)
    for k in range(nr):
        barea[k] += math.pi * (rmax / nr) ** 2 * (2 * k + 1)
    acc[A_BATHN] += 1.0
