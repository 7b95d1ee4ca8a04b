"""Event-driven MD with an *implicit far bath* (numba kernels; private module).

Bath points do not interact with each other and a thermally re-emitted point is a fresh
equilibrium point, so only points that may ever meet the needle need to be simulated.
The needle centre is confined to the square |X|, |Y| <= W_c around the current centre c
(origin of coordinates; the needle is re-centred when it leaves the square) and its disk
|r - X| <= L/2 lies inside the disk R = {|r| <= R_in}, sqrt(2) W_c + L/2 < R_in.

Tracked points (slots of the point arrays, ``KIND``):

* *inner* points (KIND 1): every bath point inside R, with the full machinery of
  ``_kernel`` (wake-ups, active zone, contact prediction). Their "wall" time ``PTW`` is
  the time at which they leave R.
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
epochs are replayed; a candidate whose path was still in reach at the start of the
oldest one is accepted and counted in A_LOOKBACK (diagnostic ``lookback_overflows``;
~1e-4 to 1e-3 of the candidates at n L^2 = 1 to 0.1).
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernel as K
from ._kernel import (ACT, CONT, EV_CONTACT, EV_DEACT, EV_ENTER, EV_EXIT, EV_RESCAN, EV_WAKE,
                      EV_WALL, EVT, HIT, IND, INF, PT, PTC, PTW, PVX, PVY, PX, PY, SIDE, _jit,
                      heap_update, rand_normal, rand_open)

# extra point int: KIND (free 0, inner 1, escapee 2); extra point float: PTE, the time at
# which an escapee enters the current R (inf if never)
KIND = 7
PTE = 7
EV_ENTR = 8
FREE, INNER, ESCAPEE = 0, 1, 2
# extra float parameters (the fp array of an implicit replica has NFP_IMP entries)
P_RIN, P_DENS = 20, 21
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
C_NACT, C_NFREE, C_NEPOCH = 0, 1, 2
#: Epochs kept in the ring buffer for the backward rejection.
EPOCHS = 64


@_jit
def _leave_time(i, t, fp, fpt):
    """Time at which inner point i (at time t) leaves the disk R (radius R_in at the origin)."""
    x = fpt[i, PX]
    y = fpt[i, PY]
    vx = fpt[i, PVX]
    vy = fpt[i, PVY]
    A = vx * vx + vy * vy
    if A == 0.0:
        fpt[i, PTW] = INF
        return
    b = x * vx + y * vy
    c = x * x + y * y - fp[P_RIN] * fp[P_RIN]
    disc = b * b - A * c
    if disc < 0.0:
        disc = 0.0
    tau = (-b + math.sqrt(disc)) / A
    if tau < 0.0:
        tau = 0.0
    fpt[i, PTW] = t + tau


@_jit
def _window_wall(i, t, fp, fpt):
    """Time at which escapee i reaches the wall of the window around the current origin."""
    tau, wid = K.wall_time(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[K.P_HALFBOX])
    fpt[i, PTW] = t + tau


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
def _new_point(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel):
    """A fresh inner point (recollision flag cleared); -1 if no free slot (an anomaly)."""
    nf = cnt[C_NFREE]
    if nf == 0:
        acc[K.A_ANOM] += 1.0
        return -1
    i = freel[nf - 1]
    cnt[C_NFREE] = nf - 1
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
    freel[cnt[C_NFREE]] = i
    cnt[C_NFREE] += 1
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
    nchk = min(ne, kb)
    # cheap pre-scan (no square roots): the oldest epoch whose R the path met during the
    # epoch; the replay starts there (untracked before it)
    v2 = vx * vx + vy * vy
    # the path is farther than |v| (tabs - T1) - |x| - |c_e| >= |v| (tabs - T1) - R - reach
    # from c_e during epoch e: no older epoch can matter once that exceeds R
    vabs = math.sqrt(v2)
    horizon = 2.0 * R + fs[S_REACH]
    first = -1
    for j in range(nchk):
        k = (ne - 1 - j) % kb
        T0 = epochs[k, 2]
        if j == 0:
            T1 = tabs - 1e-7
            if T1 <= T0:
                continue
        else:
            T1 = epochs[(ne - j) % kb, 2]
            if vabs * (tabs - T1) > horizon:
                break
        dx = x - (epochs[k, 0] - shx)
        dy = y - (epochs[k, 1] - shy)
        # p(tau) - c = d + v (tau - tabs), tau in [T0, T1]
        s = -(dx * vx + dy * vy) / v2 if v2 > 0.0 else 0.0
        lo = T0 - tabs
        hi = T1 - tabs
        if s < lo:
            s = lo
        elif s > hi:
            s = hi
        qx = dx + vx * s
        qy = dy + vy * s
        if qx * qx + qy * qy < R * R:
            first = j
    if first < 0:
        if ne > kb and vabs * (tabs - epochs[(ne - nchk + 1) % kb, 2]) <= horizon:
            k = (ne - nchk) % kb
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
            if j == nchk - 1 and ne > kb:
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
    kb = epochs.shape[0]
    k = cnt[C_NEPOCH] % kb
    epochs[k, 0] = fs[K.S_SHIFTX]
    epochs[k, 1] = fs[K.S_SHIFTY]
    epochs[k, 2] = t + fs[K.S_ORIGIN]
    cnt[C_NEPOCH] += 1
    reach = 0.0
    for j in range(min(cnt[C_NEPOCH], kb)):
        d = math.sqrt((epochs[j, 0] - fs[K.S_SHIFTX]) ** 2 + (epochs[j, 1] - fs[K.S_SHIFTY]) ** 2)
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
def inject(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, cnt, freel, epochs, rng, reem):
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
    if tracked_before(x, y, vx, vy, t, fs, fp, acc, cnt, epochs):
        acc[A_INJREJ] += 1.0
        return
    i = _new_point(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel)
    if i >= 0:
        schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)


@_jit
def replan_imp(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos):
    """Re-plan the inner points with a speed cap adapted to the needle (as _kernel.replan)."""
    K._advance_needle(t, fs, acc)
    if acc[K.A_TIME] > 20.0:
        sig = math.sqrt(0.5 * acc[K.A_V2] / acc[K.A_TIME])
    else:
        sig = math.sqrt(fp[K.P_T])
    fs[K.S_CAP] = max(fp[K.P_CAP0] * sig, 0.05 * math.sqrt(fp[K.P_T]))
    fs[K.S_EXC] = 0.0
    acc[K.A_REPLAN] += 1.0
    n = fpt.shape[0]
    for i in range(n):
        if ipt[i, KIND] == INNER:
            K._advance_point(i, t, fpt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    K._exc_time(fs, fp)


@_jit
def recentre_imp(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng):
    """Move the centre c (window, R, confinement square) onto the needle centre."""
    K._advance_needle(t, fs, acc)
    sx = fs[K.S_X]
    sy = fs[K.S_Y]
    fs[K.S_X] = 0.0
    fs[K.S_Y] = 0.0
    fs[K.S_SHIFTX] += sx
    fs[K.S_SHIFTY] += sy
    _push_epoch(t, fs, cnt, epochs)
    K._conf_time(t, fs, fp)
    fs[K.S_EXC] = 0.0
    R2 = fp[P_RIN] * fp[P_RIN]
    n = fpt.shape[0]
    for i in range(n):
        kind = ipt[i, KIND]
        if kind == FREE:
            continue
        K._advance_point(i, t, fpt)
        fpt[i, PX] -= sx
        fpt[i, PY] -= sy
        r2 = fpt[i, PX] ** 2 + fpt[i, PY] ** 2
        if kind == INNER:
            if r2 > R2:
                acc[A_LEAVE] += 1.0
                _to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt)
                _entry_time(i, t, fp, fpt)
            else:
                _leave_time(i, t, fp, fpt)
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif r2 < R2:
            # an escapee inside the new R is an inner point again (keeps its flag HIT)
            _reenter(i, t, acc, fp, fpt, ipt)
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
        if tracked_before(x, y, vx, vy, t, fs, fp, acc, cnt, epochs):
            acc[A_FILLREJ] += 1.0
            continue
        i = _new_point(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel)
        if i >= 0:
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    acc[K.A_RECENTRE] += 1.0
    K._exc_time(fs, fp)


@_jit
def _fill_mean(fp):
    """Mean number of bath points in R: n pi R_in^2."""
    return fp[P_DENS] * math.pi * fp[P_RIN] * fp[P_RIN]


@_jit
def _lens(r, R, d):
    """Area of the intersection of disks of radii r and R with centres d apart."""
    if d >= r + R:
        return 0.0
    if d <= abs(R - r):
        m = min(r, R)
        return math.pi * m * m
    a1 = (d * d + r * r - R * R) / (2.0 * d * r)
    a2 = (d * d + R * R - r * r) / (2.0 * d * R)
    a1 = min(1.0, max(-1.0, a1))
    a2 = min(1.0, max(-1.0, a2))
    q = (-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R)
    return r * r * math.acos(a1) + R * R * math.acos(a2) - 0.5 * math.sqrt(max(q, 0.0))


@_jit
def bath_sample_imp(tb, fs, fp, ip, acc, fpt, ipt, bath, barea):
    """Bath profile around the needle from the inner points (the complete bath inside R);
    the area of each annulus inside R is accumulated alongside (exact lens areas)."""
    xn, yn, th = K._needle_at(fs, tb)
    nr = ip[K.I_NRB]
    rmax = fp[K.P_RMAX]
    m = fp[K.P_M]
    n = fpt.shape[0]
    for i in range(n):
        if ipt[i, KIND] != INNER:
            continue
        dt = tb - fpt[i, PT]
        x = fpt[i, PX] + fpt[i, PVX] * dt
        y = fpt[i, PY] + fpt[i, PVY] * dt
        r = math.sqrt((x - xn) ** 2 + (y - yn) ** 2)
        if r < rmax:
            k = int(r / rmax * nr)
            bath[k, 0] += 1.0
            bath[k, 1] += 0.5 * m * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2)
    d = math.sqrt(xn * xn + yn * yn)
    prev = 0.0
    for k in range(nr):
        a = _lens(rmax * (k + 1) / nr, fp[P_RIN], d)
        barea[k] += a - prev
        prev = a
    acc[K.A_BATHN] += 1.0


@_jit
def run_implicit(fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng,
                 hist, hmom, bath, barea, reem, target, t_stop, max_events):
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
                bath_sample_imp(tg, fs, fp, ip, acc, fpt, ipt, bath, barea)
                fs[K.S_TBATH] += fp[K.P_DTB]
            elif tg == fs[S_TINJ]:
                inject(tg, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, cnt, freel, epochs, rng, reem)
                fs[S_TINJ] += _rand_exp(rng) / fs[S_RATE]
            elif tg == fs[K.S_TEXC]:
                replan_imp(tg, fs, fp, acc, fpt, ipt, hkey, hid, hpos)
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
            schedule_imp(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif ev == EV_WAKE:
            acc[K.A_WAKES] += 1.0
            xn, yn, th = K._needle_at(fs, t)
            dx = fpt[i, PX] - xn
            dy = fpt[i, PY] - yn
            ra = fp[K.P_RACT]
            if dx * dx + dy * dy < ra * ra:
                ipt[i, ACT] = 1
                ipt[i, IND] = 0
                cnt[C_NACT] = K._activate(i, alist, apos, cnt[C_NACT])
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
            K._conf_time(t, fs, fp)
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
        freel[i] = n - 1 - i
    cnt[C_NFREE] = n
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
    K._conf_time(0.0, fs, fp)
    for i in range(n):
        if ipt[i, KIND] == INNER:
            schedule_imp(i, 0.0, fs, fp, fpt, ipt, hkey, hid, hpos)
    K._exc_time(fs, fp)
