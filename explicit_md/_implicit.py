"""Event-driven MD with an *implicit far bath* (numba kernels; private module).

Bath points do not interact with each other and a thermally re-emitted point is a fresh
equilibrium point, so only points that may ever meet the needle need to be simulated.
The needle centre is confined to the disk |X| <= W_c around the current centre c (origin
of coordinates; the needle is re-centred when it leaves that disk), so its own disk
|r - X| <= L/2 lies inside the disk R = {|r| <= R_in}, W_c + L/2 < R_in.

Tracked points (slots of the point arrays, ``KIND``):

* *inner* points (KIND 1): every bath point inside R, with the full machinery of
  ``_kernel`` (wake-ups, active zone, contact prediction; with the default radii every
  inner point is within R_act of the needle, hence active, and nothing needs waking).
  Their "wall" time ``PTW`` is the time at which they leave R.
* *escapees* (KIND 2): points that left R. A straight line that leaves a convex region
  never re-enters it, so while R is fixed an escapee's only event is its arrival at the
  wall of the window (square of half-side B/2 around the centre at which it escaped),
  where it is deleted: the thermal wall re-emits a fresh equilibrium point, which
  belongs to the implicit bath.
* free slots (KIND 0), keyed +inf in the heap.

Untracked points are those whose straight path never passed through R_k during epoch k
(the interval between two re-centrings) for any k: they never came near the needle, so
they are a Poisson field at the equilibrium density n with Maxwellian velocities,
restricted to that set of trajectories. Hence

* fresh points enter R by Poisson injection at its boundary, rate
  n * 2 pi R_in * sqrt(T / (2 pi m)) (the equilibrium inward flux), entry uniform on the
  circle, inward normal velocity flux-weighted, tangential ~ N(0, T/m); a candidate is
  rejected if the rules below, replayed along its straight backward path through the
  recent epochs (``tracked_before``), say that the path is tracked now: such a point is
  represented by a tracked point (or was scattered away by the needle);
* at a re-centring, escapees inside the new R become inner points (they keep their
  recollision flag), escapees whose line enters the new R before their wall get an entry
  event, inner points outside it become escapees, and the part of the new R outside the
  old one is filled with a Poisson sample of equilibrium points, with the same backward
  rejection.

Deleting an escapee at its wall is the thermal wall of the explicit window (the wall's
re-emitted point is a fresh one), and the replay deletes it at the same wall, so the
tracked set and the implicit bath never overlap or leave a gap. The last ``EPOCHS``
epochs are replayed (an index of blocks of ``BLOCK`` epochs, each with the radius of its
centres, lets the scan skip the blocks the path never came near); a candidate whose path
was still in reach at the start of the oldest one is accepted and counted in A_LOOKBACK
(diagnostics ``lookback_overflows`` and ``lookback_overflow_fraction``; measured 1.8e-5 of
the candidates at n L^2 = 1 and 6.4e-5 at 0.1, alpha = 0.9, M = m, in the default 20 L
window with 1024 epochs; 256 epochs gave 4.2e-4 and 1.1e-3).

Because the inner points are exactly the bath inside R, a re-centring changes no planned
event except the time at which a point leaves R (``recentre_imp``), and the bath profile
around the needle counts the tracked points and adds the untracked bath outside R by
Monte Carlo with the same replay (``bath_sample_imp``).
"""

from __future__ import annotations

import math

from needlebath._rng import normal_box_muller as rand_normal
from needlebath._rng import uniform_open as rand_open

from . import _kernel as K
from ._kernel import (ACT, CONT, EV_CONTACT, EV_DEACT, EV_ENTER, EV_EXIT, EV_RESCAN, EV_WAKE,
                      EV_WALL, EVT, IND, INF, PT, PTC, PTW, PVX, PVY, PX, PY, SIDE, _jit,
                      heap_update)

# extra point int: KIND (free 0, inner 1, escapee 2); extra point float: PTE, the time at
# which an escapee enters the current R (inf if never)
KIND = 7
PTE = 7
EV_ENTR = 8
FREE, INNER, ESCAPEE = 0, 1, 2
# extra float parameters (the fp array of an implicit replica has NFP_IMP entries)
P_RIN, P_DENS, P_NMC = 20, 21, 22
NFP_IMP = 24
# extra int parameters
I_MARGIN = 8
# extra needle/global state
S_TINJ = 17
S_RATE = 18
S_REACH = 19  # max |c_e - c| over the epochs kept (bounds the backward scan)
# extra accumulators
(A_INJ, A_INJREJ, A_FILL, A_FILLREJ, A_LEAVE, A_REENTER, A_LOOKBACK, A_DELETED) = range(24, 32)
# counters cnt[:]
C_NACT, C_NFREE, C_NEPOCH, C_NLIVE = 0, 1, 2, 3
# columns of the slot lists ``freel``: the stack of free slots, the list of the live
# (tracked) slots, and each slot's position in that list (-1 if free): the O(N) passes
# (re-centring, re-plan, bath profile) visit the tracked points only
F_FREE, F_LIVE, F_LPOS = 0, 1, 2
#: Epochs kept in the ring buffer for the backward rejection, and epochs per block of its
#: index (the ring's columns: centre x, centre y, start time, block radius EP_RAD).
EPOCHS = 1024
BLOCK = 16
EP_COLS = 4
EP_RAD = 3


@_jit
def _disk_exit(x, y, vx, vy, r):
    """Time after which (x, y) moving at (vx, vy) leaves the disk |p| < r about the origin
    (0 if it is outside and leaving, inf if it is at rest)."""
    A = vx * vx + vy * vy
    if A == 0.0:
        return INF
    b = x * vx + y * vy
    c = x * x + y * y - r * r
    disc = b * b - A * c
    if disc < 0.0:
        disc = 0.0
    tau = (-b + math.sqrt(disc)) / A
    return tau if tau > 0.0 else 0.0


@_jit
def _leave_time(i, t, fp, fpt):
    """Time at which inner point i (at time t) leaves the disk R (radius R_in at the origin)."""
    fpt[i, PTW] = t + _disk_exit(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[P_RIN])


@_jit
def _window_wall(i, t, fp, fpt):
    """Time at which escapee i reaches the wall of the window around the current origin."""
    tau, wid = K.wall_time(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[K.P_HALFBOX])
    fpt[i, PTW] = t + tau


@_jit
def conf_time(t, fs, fp):
    """Time at which the needle centre leaves the confinement disk |X| <= W_c."""
    fs[K.S_TCONF] = fs[K.S_TN] + _disk_exit(fs[K.S_X], fs[K.S_Y], fs[K.S_VX], fs[K.S_VY],
                                            fp[K.P_WCONF])


@_jit
def schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos):
    k = ipt[i, KIND]
    if k == INNER:
        K.schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    elif k == ESCAPEE:
        if fpt[i, PTE] < fpt[i, PTW]:
            ipt[i, EVT] = EV_ENTR
            heap_update(hkey, hid, hpos, i, fpt[i, PTE])
        else:
            ipt[i, EVT] = EV_WALL
            heap_update(hkey, hid, hpos, i, fpt[i, PTW])
    else:
        ipt[i, EVT] = K.EV_NONE
        heap_update(hkey, hid, hpos, i, INF)


@_jit
def _to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt):
    if ipt[i, ACT] != 0:
        cnt[C_NACT] = K._deactivate(i, alist, apos, cnt[C_NACT])
    ipt[i, ACT] = 0
    ipt[i, IND] = 0
    ipt[i, CONT] = 0
    ipt[i, KIND] = ESCAPEE
    fpt[i, PTE] = INF
    _window_wall(i, t, fp, fpt)


@_jit
def _entry_time(i, t, fp, fpt):
    """Time at which escapee i (at time t, outside R) enters R; inf if never."""
    tin, tout = _chord(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], 0.0, 0.0, fp[P_RIN], t)
    fpt[i, PTE] = tin if tin > t else INF


@_jit
def _reenter(i, t, acc, fp, fpt, ipt):
    acc[A_REENTER] += 1.0
    ipt[i, KIND] = INNER
    ipt[i, ACT] = 0
    ipt[i, IND] = 0
    fpt[i, PTE] = INF
    _leave_time(i, t, fp, fpt)


@_jit
def _wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt):
    """Activate point i if it is within R_act of the needle: at a wake-up, and at once for
    a point that joins R (what its immediate wake-up would do, without the event)."""
    xn, yn, th = K._needle_at(fs, t)
    dx = fpt[i, PX] - xn
    dy = fpt[i, PY] - yn
    ra = fp[K.P_RACT]
    if ipt[i, ACT] == 0 and dx * dx + dy * dy < ra * ra:
        ipt[i, ACT] = 1
        ipt[i, IND] = 0
        cnt[C_NACT] = K._activate(i, alist, apos, cnt[C_NACT])


@_jit
def _new_point(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel):
    """A fresh inner point (recollision flag cleared); -1 if no free slot (an anomaly)."""
    nf = cnt[C_NFREE]
    if nf == 0:
        acc[K.A_ANOM] += 1.0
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
    for k in range(K.NPI):
        ipt[i, k] = 0
    ipt[i, KIND] = INNER
    fpt[i, PTE] = INF
    _leave_time(i, t, fp, fpt)
    return i


@_jit
def _delete(i, fpt, ipt, hkey, hid, hpos, cnt, freel):
    ipt[i, KIND] = FREE
    ipt[i, ACT] = 0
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


@_jit
def _chord(x, y, vx, vy, cx, cy, R, t):
    """Times (tin, tout) at which the line p(tau) = (x, y) + v (tau - t) enters and leaves
    the disk |p - c| < R; (inf, inf) if it misses."""
    dx = x - cx
    dy = y - cy
    A = vx * vx + vy * vy
    c = dx * dx + dy * dy - R * R
    if A == 0.0:
        if c < 0.0:
            return -INF, INF
        return INF, INF
    b = dx * vx + dy * vy
    disc = b * b - A * c
    if disc <= 0.0:
        return INF, INF
    sq = math.sqrt(disc)
    return t + (-b - sq) / A, t + (-b + sq) / A


@_jit
def _wall_after(x, y, vx, vy, t, tau, cx, cy, hb):
    """Absolute time at which the line reaches the wall of the window (half-side hb) around
    c, from its position at time tau."""
    px = x + vx * (tau - t) - cx
    py = y + vy * (tau - t) - cy
    tw, wid = K.wall_time(px, py, vx, vy, hb)
    return tau + tw


@_jit
def _closest2(x, y, vx, vy, v2, cx, cy, lo, hi):
    """Squared smallest distance from (cx, cy) of the path (x, y) + v s, s in [lo, hi]."""
    dx = x - cx
    dy = y - cy
    s = -(dx * vx + dy * vy) / v2 if v2 > 0.0 else 0.0
    if s < lo:
        s = lo
    elif s > hi:
        s = hi
    qx = dx + vx * s
    qy = dy + vy * s
    return qx * qx + qy * qy


@_jit
def tracked_before(x, y, vx, vy, t, fs, fp, acc, cnt, epochs):
    """Whether a bath point at (x, y) with velocity (vx, vy) at time t, followed back along
    its straight path, is one the simulation tracks (an inner point or an escapee) or one
    it tracked and deleted at a wall since.

    The rules of the event loop are replayed forward along the line through the epochs
    kept in ``epochs[k % EPOCHS] = (centre x, centre y, start time)`` (absolute): a point
    inside R_e at the start of the oldest epoch is inner; untracked -> inner on entering
    R_e during epoch e; inner -> escapee on leaving R_e or at a re-centring that leaves it
    outside the new R (deletion time: the wall of the window around the centre of that
    epoch); escapee -> inner inside the new R at a re-centring or on entering it later in
    the epoch before its deletion; escapee -> untracked at its deletion. If the path
    would have been tracked (and not deleted) at t, a fresh equilibrium point there would
    duplicate a tracked one (or one the needle scattered away): it is rejected.
    """
    ne = cnt[C_NEPOCH]
    kb = epochs.shape[0]
    tabs = t + fs[K.S_ORIGIN]
    R = fp[P_RIN]
    hb = fp[K.P_HALFBOX]
    shx = fs[K.S_SHIFTX]
    shy = fs[K.S_SHIFTY]
    # the epochs scanned: those of the last kb // BLOCK blocks (the oldest block of the
    # ring is partly overwritten by the newest one and is no longer scanned)
    qn = (ne - 1) // BLOCK
    e_lo = max(0, qn - kb // BLOCK + 1) * BLOCK
    nchk = ne - e_lo
    older = e_lo > 0  # epochs before the scanned ones exist
    # cheap pre-scan (no square roots): the oldest epoch whose R the path met during the
    # epoch; the replay starts there (untracked before it). Blocks of BLOCK epochs whose
    # centres lie within EP_RAD of the block's first centre are skipped whole when the path
    # stays farther than R + EP_RAD from that centre during the block.
    v2 = vx * vx + vy * vy
    # the path is farther than |v| (tabs - T1) - |x| - |c_e| >= |v| (tabs - T1) - R - reach
    # from c_e during epoch e: no older epoch can matter once that exceeds R
    vabs = math.sqrt(v2)
    horizon = 2.0 * R + fs[S_REACH]
    first = -1
    for q in range(qn, e_lo // BLOCK - 1, -1):
        eb = q * BLOCK
        ee = min(ne - 1, eb + BLOCK - 1)  # newest epoch of the block
        if q == qn:
            Tb1 = tabs - 1e-7
        else:
            Tb1 = epochs[(ee + 1) % kb, 2]
            if vabs * (tabs - Tb1) > horizon:
                break
        kb0 = eb % kb
        Tb0 = epochs[kb0, 2]
        if Tb1 > Tb0:
            rb = R + epochs[kb0, EP_RAD]
            if _closest2(x, y, vx, vy, v2, epochs[kb0, 0] - shx, epochs[kb0, 1] - shy,
                         Tb0 - tabs, Tb1 - tabs) >= rb * rb:
                continue
        for e in range(ee, eb - 1, -1):
            k = e % kb
            T0 = epochs[k, 2]
            T1 = tabs - 1e-7 if e == ne - 1 else epochs[(e + 1) % kb, 2]
            if T1 <= T0:
                continue
            if _closest2(x, y, vx, vy, v2, epochs[k, 0] - shx, epochs[k, 1] - shy,
                         T0 - tabs, T1 - tabs) < R * R:
                first = ne - 1 - e
    if first < 0:
        if older and vabs * (tabs - epochs[(e_lo + 1) % kb, 2]) <= horizon:
            k = e_lo % kb
            T0 = epochs[k, 2]
            px = x + vx * (T0 - tabs) - (epochs[k, 0] - shx)
            py = y + vy * (T0 - tabs) - (epochs[k, 1] - shy)
            if abs(px) < hb and abs(py) < hb:
                acc[A_LOOKBACK] += 1.0
        return False
    state = FREE
    tdel = INF
    for j in range(first, -1, -1):
        k = (ne - 1 - j) % kb
        T0 = epochs[k, 2]
        if j == 0:
            # the current epoch, up to just before t (the candidate itself enters R at t,
            # or is placed in R at a re-centring at t = T0)
            T1 = tabs - 1e-7
            if T1 <= epochs[k, 2]:
                break
        else:
            T1 = epochs[(ne - j) % kb, 2]
        cx = epochs[k, 0] - shx
        cy = epochs[k, 1] - shy
        tin, tout = _chord(x, y, vx, vy, cx, cy, R, tabs)
        inside = tin < T0 and T0 < tout
        if j == first:
            if inside:
                state = INNER
            if j == nchk - 1 and older:
                acc[A_LOOKBACK] += 1.0
        elif state == INNER and not inside:
            state = ESCAPEE
            tdel = _wall_after(x, y, vx, vy, tabs, T0, cx, cy, hb)
        elif state == ESCAPEE and inside:
            state = INNER
        tau = T0
        for _ in range(6):
            if state == FREE:
                if tin < T1 and tout > tau:
                    state = INNER
                    tau = max(tin, tau)
                else:
                    break
            elif state == INNER:
                if tout < T1:
                    state = ESCAPEE
                    tdel = _wall_after(x, y, vx, vy, tabs, tout, cx, cy, hb)
                    tau = tout
                else:
                    break
            else:
                nin = tin if tin > tau else INF
                if nin < tdel and nin < T1:
                    state = INNER
                    tau = nin
                elif tdel < T1:
                    state = FREE
                    tau = tdel
                else:
                    break
    return state != FREE


@_jit
def _push_epoch(t, fs, cnt, epochs):
    """Start an epoch at the current centre: its row (centre, start time), the radius of
    its block (max distance of the block's centres from its first one), and S_REACH, a
    bound on max |c_e - c| over the scanned epochs (bounds the scan of tracked_before)."""
    kb = epochs.shape[0]
    e = cnt[C_NEPOCH]
    k = e % kb
    cx = fs[K.S_SHIFTX]
    cy = fs[K.S_SHIFTY]
    epochs[k, 0] = cx
    epochs[k, 1] = cy
    epochs[k, 2] = t + fs[K.S_ORIGIN]
    epochs[k, EP_RAD] = 0.0
    k0 = k - k % BLOCK
    d = math.sqrt((cx - epochs[k0, 0]) ** 2 + (cy - epochs[k0, 1]) ** 2)
    if d > epochs[k0, EP_RAD]:
        epochs[k0, EP_RAD] = d
    cnt[C_NEPOCH] = e + 1
    qn = e // BLOCK
    reach = 0.0
    for q in range(max(0, qn - kb // BLOCK + 1), qn + 1):
        k0 = (q * BLOCK) % kb
        d = math.sqrt((epochs[k0, 0] - cx) ** 2 + (epochs[k0, 1] - cy) ** 2) + epochs[k0, EP_RAD]
        if d > reach:
            reach = d
    fs[S_REACH] = reach


@_jit
def _rand_exp(rng):
    return -math.log(rand_open(rng))


@_jit
def _poisson(lam, rng):
    """Poisson variate (product of uniforms; lam is at most a few hundred here: for large
    lam, a sum of Poisson(<= 30) pieces keeps exp(-lam) representable)."""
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


@_jit
def _admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs):
    """A fresh equilibrium candidate (injected at the boundary of R, or filled in at a
    re-centring) becomes an inner point unless its backward path is tracked; returns
    whether it was admitted."""
    if tracked_before(x, y, vx, vy, t, fs, fp, acc, cnt, epochs):
        return False
    i = _new_point(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel)
    if i >= 0:
        _wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
        schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    return True


@_jit
def inject(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng, reem):
    """One Poisson injection attempt at the boundary of R (equilibrium inward flux)."""
    R = fp[P_RIN]
    sig = math.sqrt(fp[K.P_T] / fp[K.P_M])
    phi = 2.0 * math.pi * rand_open(rng)
    ex = math.cos(phi)
    ey = math.sin(phi)
    vn = sig * math.sqrt(-2.0 * math.log(rand_open(rng)))
    vt = sig * rand_normal(rng)
    acc[A_INJ] += 1.0
    k = int(acc[K.A_REEMN])
    if k < reem.shape[0]:
        reem[k, 0] = vn
        reem[k, 1] = vt
        acc[K.A_REEMN] += 1.0
    x = R * ex
    y = R * ey
    vx = -vn * ex - vt * ey
    vy = -vn * ey + vt * ex
    if not _admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt,
                  freel, epochs):
        acc[A_INJREJ] += 1.0


@_jit
def replan_imp(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel):
    """Re-plan the inner points with a speed cap adapted to the needle (as _kernel.replan)."""
    K._advance_needle(t, fs, acc)
    if acc[K.A_TIME] > 20.0:
        sig = math.sqrt(0.5 * acc[K.A_V2] / acc[K.A_TIME])
    else:
        sig = math.sqrt(fp[K.P_T])
    fs[K.S_CAP] = max(fp[K.P_CAP0] * sig, 0.05 * math.sqrt(fp[K.P_T]))
    fs[K.S_EXC] = 0.0
    acc[K.A_REPLAN] += 1.0
    for m in range(cnt[C_NLIVE]):
        i = freel[m, F_LIVE]
        if ipt[i, KIND] == INNER:
            K._advance_point(i, t, fpt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    K._exc_time(fs, fp)


@_jit
def recentre_imp(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng):
    """Move the centre c (window, R, confinement disk) onto the needle centre."""
    K._advance_needle(t, fs, acc)
    sx = fs[K.S_X]
    sy = fs[K.S_Y]
    fs[K.S_X] = 0.0
    fs[K.S_Y] = 0.0
    fs[K.S_SHIFTX] += sx
    fs[K.S_SHIFTY] += sy
    _push_epoch(t, fs, cnt, epochs)
    conf_time(t, fs, fp)
    # events are relative to the needle and the wake-up test has no square here, so the
    # shift leaves every planned event valid (and the excess displacement S_EXC counting)
    # except the times at which points leave R, which moved
    R2 = fp[P_RIN] * fp[P_RIN]
    for m in range(cnt[C_NLIVE]):
        i = freel[m, F_LIVE]
        kind = ipt[i, KIND]
        K._advance_point(i, t, fpt)
        fpt[i, PX] -= sx
        fpt[i, PY] -= sy
        r2 = fpt[i, PX] ** 2 + fpt[i, PY] ** 2
        if kind == INNER:
            if r2 > R2:
                acc[A_LEAVE] += 1.0
                _to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt)
                _entry_time(i, t, fp, fpt)
                schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
            else:
                _leave_time(i, t, fp, fpt)
                # the planned event stands unless it was leaving the old R, or the new
                # exit comes first (the contact and wake-up searches stop at the exit)
                if ipt[i, EVT] == EV_WALL or fpt[i, PTW] < hkey[hpos[i]]:
                    schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif r2 < R2:
            # an escapee inside the new R is an inner point again (keeps its flag HIT)
            _reenter(i, t, acc, fp, fpt, ipt)
            _wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        else:
            # other escapees keep their wall time (a time, unchanged by the shift), but the
            # line of one that left an earlier R may enter the new one before that
            old = fpt[i, PTE]
            _entry_time(i, t, fp, fpt)
            if fpt[i, PTE] != old:
                schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    # fill the part of the new R outside the old one (old centre at (-sx, -sy))
    R = fp[P_RIN]
    sig = math.sqrt(fp[K.P_T] / fp[K.P_M])
    npois = _poisson(_fill_mean(fp), rng)
    for _ in range(npois):
        # uniform in the disk R
        rr = R * math.sqrt(rand_open(rng))
        ph = 2.0 * math.pi * rand_open(rng)
        x = rr * math.cos(ph)
        y = rr * math.sin(ph)
        if (x + sx) ** 2 + (y + sy) ** 2 <= R2:
            continue
        vx = sig * rand_normal(rng)
        vy = sig * rand_normal(rng)
        acc[A_FILL] += 1.0
        if not _admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt,
                      freel, epochs):
            acc[A_FILLREJ] += 1.0
    acc[K.A_RECENTRE] += 1.0


@_jit
def _fill_mean(fp):
    """Mean number of bath points in R: n pi R_in^2."""
    return fp[P_DENS] * math.pi * fp[P_RIN] * fp[P_RIN]


@_jit
def bath_sample_imp(tb, fs, fp, ip, acc, fpt, ipt, bath, barea, cnt, freel, epochs, rng_mc):
    """Bath profile around the needle over whole annuli r < rmax at time tb.

    The tracked points (inner points, which are the whole bath inside R, and escapees)
    are counted. The rest of the bath outside R is the untracked equilibrium field, whose
    density at (x, v) is n f_M(v) when ``tracked_before`` says the line is untracked and 0
    otherwise: it is integrated by Monte Carlo, P_NMC candidates uniform in the disk
    r < rmax with Maxwellian velocities, each candidate outside R that the test accepts
    standing for n pi rmax^2 / P_NMC points (unbiased; its own stream ``rng_mc``, so the
    dynamics does not depend on whether the profile is sampled).

    Counting only the inner points, each annulus normalised by its area inside R, is
    biased: the centre of R is a past position of the needle, and the bath is not uniform
    around where the needle was (at alpha = 1, n L^2 = 1: density and temperature 0.25 %
    low within 0.3 L of the edge of R, 3 sigma).
    """
    xn, yn, th = K._needle_at(fs, tb)
    nr = ip[K.I_NRB]
    rmax = fp[K.P_RMAX]
    m = fp[K.P_M]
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
    R2 = fp[P_RIN] * fp[P_RIN]
    nmc = int(fp[P_NMC])
    w = fp[P_DENS] * math.pi * rmax * rmax / nmc
    sig = math.sqrt(fp[K.P_T] / m)
    lookback = acc[A_LOOKBACK]  # the diagnostic counts the dynamics' candidates only
    for _ in range(nmc):
        r = rmax * math.sqrt(rand_open(rng_mc))
        ph = 2.0 * math.pi * rand_open(rng_mc)
        x = xn + r * math.cos(ph)
        y = yn + r * math.sin(ph)
        if x * x + y * y < R2:
            continue
        vx = sig * rand_normal(rng_mc)
        vy = sig * rand_normal(rng_mc)
        if not tracked_before(x, y, vx, vy, tb, fs, fp, acc, cnt, epochs):
            k = int(r / rmax * nr)
            bath[k, 0] += w
            bath[k, 1] += w * 0.5 * m * (vx * vx + vy * vy)
    acc[A_LOOKBACK] = lookback
    for k in range(nr):
        barea[k] += math.pi * (rmax / nr) ** 2 * (2 * k + 1)
    acc[K.A_BATHN] += 1.0


@_jit
def run_implicit(fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng,
                 rng_mc, hist, hmom, bath, barea, reem, target, t_stop, max_events):
    """Event loop of the implicit-far-bath MD (cf. ``_kernel.run_events``). Returns 0
    (target reached), 1 (t_stop reached), -1 (event budget exhausted) or -2 (fewer free
    slots than ip[I_MARGIN]: grow the arrays and call again)."""
    start = acc[K.A_COLL]
    events = 0
    hist_on = ip[K.I_HIST] != 0
    bath_on = ip[K.I_BATH] != 0
    margin = ip[I_MARGIN]
    status = 0
    while True:
        if cnt[C_NFREE] < margin:
            status = -2
            break
        tstop = t_stop - fs[K.S_ORIGIN]
        te = hkey[0]
        tg = fs[K.S_TCONF]
        if fs[K.S_TEXC] < tg:
            tg = fs[K.S_TEXC]
        if fs[S_TINJ] < tg:
            tg = fs[S_TINJ]
        if hist_on and fs[K.S_TSAMP] < tg:
            tg = fs[K.S_TSAMP]
        if bath_on and fs[K.S_TBATH] < tg:
            tg = fs[K.S_TBATH]
        if tstop < tg:
            tg = tstop
        if tg <= te:
            if tg == tstop:
                fs[K.S_T] = tstop
                status = 1
                break
            fs[K.S_T] = tg
            if hist_on and tg == fs[K.S_TSAMP]:
                K._hist_sample(tg, fs, fp, ip, acc, hist, hmom)
                fs[K.S_TSAMP] += fp[K.P_DTS]
            elif bath_on and tg == fs[K.S_TBATH]:
                bath_sample_imp(tg, fs, fp, ip, acc, fpt, ipt, bath, barea, cnt, freel, epochs, rng_mc)
                fs[K.S_TBATH] += fp[K.P_DTB]
            elif tg == fs[S_TINJ]:
                inject(tg, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng, reem)
                fs[S_TINJ] += _rand_exp(rng) / fs[S_RATE]
            elif tg == fs[K.S_TEXC]:
                replan_imp(tg, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel)
            else:
                recentre_imp(tg, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt,
                             freel, epochs, rng)
            continue
        events += 1
        if events > max_events:
            status = -1
            break
        i = hid[0]
        t = te
        fs[K.S_T] = t
        ev = ipt[i, EVT]
        K._advance_point(i, t, fpt)
        if ev == EV_WALL:
            if ipt[i, KIND] == ESCAPEE:
                # the window wall re-emits a fresh point: it belongs to the implicit bath
                acc[K.A_WALLS] += 1.0
                _delete(i, fpt, ipt, hkey, hid, hpos, cnt, freel)
            else:
                acc[A_LEAVE] += 1.0
                _to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt)
                schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_ENTR:
            _reenter(i, t, acc, fp, fpt, ipt)
            _wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_WAKE:
            acc[K.A_WAKES] += 1.0
            _wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_DEACT:
            ipt[i, ACT] = 0
            ipt[i, IND] = 0
            ipt[i, CONT] = 0
            cnt[C_NACT] = K._deactivate(i, alist, apos, cnt[C_NACT])
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_ENTER:
            acc[K.A_ENTER] += 1.0
            K.enter_disk(i, t, fs, fpt, ipt)
            ipt[i, IND] = 1
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_EXIT:
            ipt[i, IND] = 0
            ipt[i, CONT] = 0
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_RESCAN:
            acc[K.A_RESCAN] += 1.0
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_CONTACT:
            K._collide(i, t, fs, fp, acc, fpt, ipt)
            _leave_time(i, t, fp, fpt)
            conf_time(t, fs, fp)
            K._exc_time(fs, fp)
            if ipt[i, ACT] == 0:
                schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
            nact = cnt[C_NACT]
            for k in range(nact):
                schedule_imp(alist[k], t, fs, fp, fpt, ipt, hkey, hid, hpos)
            if t > fp[K.P_REBASE]:
                K.rebase(t, fs, fpt, hkey)
                fs[S_TINJ] -= t
                for k in range(fpt.shape[0]):
                    fpt[k, PTE] -= t
            if acc[K.A_COLL] - start >= target:
                status = 0
                break
        else:
            acc[K.A_ANOM] += 1.0
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    acc[K.A_EVENTS] += events
    return status


@_jit
def init_implicit(fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng):
    """Equilibrium start: a Poisson sample of points uniform in R with Maxwellian
    velocities (the rest of the bath is implicit and at equilibrium), the needle at the
    centre with Maxwellian velocities at the bath temperature."""
    T = fp[K.P_T]
    fs[K.S_X] = 0.0
    fs[K.S_Y] = 0.0
    fs[K.S_VX] = math.sqrt(T) * rand_normal(rng)
    fs[K.S_VY] = math.sqrt(T) * rand_normal(rng)
    fs[K.S_TH] = 2.0 * math.pi * rand_open(rng)
    fs[K.S_OM] = math.sqrt(T / fp[K.P_I]) * rand_normal(rng)
    fs[K.S_TN] = 0.0
    fs[K.S_T] = 0.0
    fs[K.S_ORIGIN] = 0.0
    fs[K.S_CAP] = fp[K.P_CAP0] * math.sqrt(T)
    fs[K.S_EXC] = 0.0
    fs[K.S_TSAMP] = 0.0
    fs[K.S_TBATH] = 0.0
    fs[K.S_SHIFTX] = 0.0
    fs[K.S_SHIFTY] = 0.0
    R = fp[P_RIN]
    sig = math.sqrt(T / fp[K.P_M])
    fs[S_RATE] = fp[P_DENS] * 2.0 * math.pi * R * sig / math.sqrt(2.0 * math.pi)
    fs[S_TINJ] = _rand_exp(rng) / fs[S_RATE]
    n = fpt.shape[0]
    for i in range(n):
        hkey[i] = INF
        hid[i] = i
        hpos[i] = i
        apos[i] = -1
        for k in range(K.NPI):
            ipt[i, k] = 0
        freel[i, F_FREE] = n - 1 - i
        freel[i, F_LPOS] = -1
    cnt[C_NFREE] = n
    cnt[C_NLIVE] = 0
    cnt[C_NACT] = 0
    cnt[C_NEPOCH] = 0
    _push_epoch(0.0, fs, cnt, epochs)
    cs = math.cos(fs[K.S_TH])
    sn = math.sin(fs[K.S_TH])
    npois = _poisson(_fill_mean(fp), rng)
    for _ in range(npois):
        rr = R * math.sqrt(rand_open(rng))
        ph = 2.0 * math.pi * rand_open(rng)
        x = rr * math.cos(ph)
        y = rr * math.sin(ph)
        i = _new_point(x, y, sig * rand_normal(rng), sig * rand_normal(rng), 0.0, fs, fp, acc,
                       fpt, ipt, hkey, hid, hpos, cnt, freel)
        if i < 0:
            continue
        r2 = x * x + y * y
        if r2 < fp[K.P_RACT] ** 2:
            ipt[i, ACT] = 1
            cnt[C_NACT] = K._activate(i, alist, apos, cnt[C_NACT])
            if r2 < fp[K.P_HALF] ** 2:
                ipt[i, IND] = 1
                d = y * cs - x * sn
                ipt[i, SIDE] = 1 if d > 0.0 else -1
    conf_time(0.0, fs, fp)
    for m in range(cnt[C_NLIVE]):
        schedule_imp(freel[m, F_LIVE], 0.0, fs, fp, fpt, ipt, hkey, hid, hpos)
    K._exc_time(fs, fp)
