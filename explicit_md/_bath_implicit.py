"""The implicit far bath of the MD (numba): only the bath points that may meet the needle
are simulated.

Private module; the event loop is ``_events.run``. Bath points do not interact with each
other and a thermally re-emitted point is a fresh equilibrium point, so only points that
may ever meet the needle need to be simulated. The needle centre is confined to the disk
|X| <= W_c around the current centre c (origin of window coordinates; the needle is
re-centred when it leaves that disk, ``conf_time``), so its own disk |r - X| <= L/2 lies
inside the disk R = {|r| <= R_in}, W_c + L/2 < R_in.

Tracked points (slots of the point arrays, ``KIND``):

* *inner* points (INNER): every bath point inside R, with the whole machinery of
  ``_schedule`` (wake-ups, active zone, contact prediction; with the default radii every
  inner point is within R_act of the needle, hence active, and nothing needs waking).
  Their PTW is the time at which they leave R (``set_rim``).
* *escapees* (ESCAPEE): points that left R. A straight line that leaves a convex region
  never re-enters it, so while R is fixed an escapee's only event is its arrival at the
  wall of the window (square of half-side B/2 around the centre at which it escaped),
  where it is deleted: the thermal wall re-emits a fresh equilibrium point, which
  belongs to the implicit bath.
* free slots (FREE), keyed +inf in the heap. ``freel`` holds the stack of free slots and
  the list of live ones, so the O(N) passes visit the tracked points only.

Untracked points are those whose straight path never passed through R_k during epoch k
(the interval between two re-centrings) for any k: they never came near the needle, so
they are a Poisson field at the equilibrium density n with Maxwellian velocities,
restricted to that set of trajectories. Hence

* fresh points enter R by Poisson injection at its boundary (``inject``), rate
  n * 2 pi R_in * sqrt(T / (2 pi m)) (the equilibrium inward flux), entry uniform on the
  circle, inward normal velocity flux-weighted, tangential ~ N(0, T/m); a candidate is
  rejected if the rules below, replayed along its straight backward path through the
  recent epochs (``tracked_before``), say that the path is tracked now: such a point is
  represented by a tracked point (or was scattered away by the needle);
* at a re-centring (``recentre``), escapees inside the new R become inner points (they
  keep their recollision flag), escapees whose line enters the new R before their wall
  get an entry event, inner points outside it become escapees, and the part of the new R
  outside the old one is filled with a Poisson sample of equilibrium points, with the
  same backward rejection.

Deleting an escapee at its wall is the thermal wall of the explicit window (the wall's
re-emitted point is a fresh one), and the replay deletes it at the same wall, so the
tracked set and the implicit bath never overlap or leave a gap. The last EPOCHS epochs
are replayed (an index of blocks of BLOCK epochs, each with the radius of its centres,
lets the scan skip the blocks the path never came near); a candidate whose path was still
in reach at the start of the oldest one is accepted and counted in A_LOOKBACK
(diagnostics ``lookback_overflows`` and ``lookback_overflow_fraction``).

Because the inner points are exactly the bath inside R, a re-centring changes no planned
event except the time at which a point leaves R, and the bath profile around the needle
counts the tracked points and adds the untracked bath outside R by Monte Carlo with the
same replay (``sample_bath``).
"""

from __future__ import annotations

import math

from needlebath._numba import jit
from needlebath._rng import normal_box_muller as rand_normal
from needlebath._rng import uniform_open as rand_open

from ._geometry import chord, closest2, disk_exit, wall_after
from ._heap import heap_update
from ._layout import (ACT, A_ANOM, A_BATHN, A_FILL, A_FILLREJ, A_INJ, A_INJREJ, A_LEAVE,
                      A_LOOKBACK, A_RECENTRE, A_REEMN, A_REENTER, BLOCK, CONT, C_NACT, C_NEPOCH,
                      C_NFREE, C_NLIVE, EP_RAD, EP_T0, EP_X, EP_Y, ESCAPEE, EVT, EV_NONE,
                      EV_REENTER, EV_WALL, FREE, F_FREE, F_LIVE, F_LPOS, IND, INNER, I_NRB, KIND,
                      NPI, PT, PTC, PTE, PTW, PVX, PVY, PX, PY, P_DENS, P_HALFBOX, P_M, P_NMC,
                      P_RIN, P_RMAX, P_T, P_WCONF, S_ORIGIN, S_RATE, S_REACH, S_SHIFTX, S_SHIFTY,
                      S_TCONF, S_TH, S_TINJ, S_TN, S_VX, S_VY, S_X, S_Y)
from ._schedule import (advance_point, deactivate, needle_at, place_at_start, schedule, set_wall,
                        shift_origin, wake_now)

INF = math.inf

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


# ---- the disk R and the confinement disk --------------------------------------------------
@_inline
def conf_time(fs, fp):
    """S_TCONF: when the needle centre leaves the confinement disk |X| <= W_c."""
    fs[S_TCONF] = fs[S_TN] + disk_exit(fs[S_X], fs[S_Y], fs[S_VX], fs[S_VY], fp[P_WCONF])


@_inline
def set_rim(i, t, fp, fpt):
    """PTW of inner point i (at time t): when its line leaves the disk R."""
    fpt[i, PTW] = t + disk_exit(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], fp[P_RIN])


@_inline
def entry_time(i, t, fp, fpt):
    """PTE of escapee i (at time t, outside R): when its line enters R; inf if never."""
    tin, tout = chord(fpt[i, PX], fpt[i, PY], fpt[i, PVX], fpt[i, PVY], 0.0, 0.0, fp[P_RIN], t)
    fpt[i, PTE] = tin if tin > t else INF


# ---- the next event of a slot -------------------------------------------------------------
@_jit
def schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos):
    """Slot i's next event: an inner point's from ``_schedule.schedule``; an escapee's
    re-entry into R (EV_REENTER) or its wall (EV_WALL), whichever comes first; none for a
    free slot."""
    k = ipt[i, KIND]
    if k == INNER:
        schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    elif k == ESCAPEE:
        if fpt[i, PTE] < fpt[i, PTW]:
            ipt[i, EVT] = EV_REENTER
            heap_update(hkey, hid, hpos, i, fpt[i, PTE])
        else:
            ipt[i, EVT] = EV_WALL
            heap_update(hkey, hid, hpos, i, fpt[i, PTW])
    else:
        ipt[i, EVT] = EV_NONE
        heap_update(hkey, hid, hpos, i, INF)


@_jit
def reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel):
    """Every inner point moved to t and its next event planned anew (an escapee's events
    do not depend on the needle)."""
    for m in range(cnt[C_NLIVE]):
        i = freel[m, F_LIVE]
        if ipt[i, KIND] == INNER:
            advance_point(i, t, fpt)
            schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)


# ---- changes of kind ----------------------------------------------------------------------
@_jit
def to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt):
    """Inner point i leaves R at time t: an escapee flying to the window wall."""
    if ipt[i, ACT] != 0:
        cnt[C_NACT] = deactivate(i, alist, apos, cnt[C_NACT])
    ipt[i, ACT] = 0
    ipt[i, IND] = 0
    ipt[i, CONT] = 0
    ipt[i, KIND] = ESCAPEE
    fpt[i, PTE] = INF
    set_wall(i, t, fp, fpt, ipt)


@_inline
def reenter(i, t, acc, fp, fpt, ipt):
    """Escapee i is inside R at time t: an inner point again (it keeps its recollision flag
    HIT); the caller wakes it (``_schedule.wake_now``) and plans its next event."""
    acc[A_REENTER] += 1.0
    ipt[i, KIND] = INNER
    ipt[i, ACT] = 0
    ipt[i, IND] = 0
    fpt[i, PTE] = INF
    set_rim(i, t, fp, fpt)


@_jit
def new_point(x, y, vx, vy, t, fp, acc, fpt, ipt, cnt, freel):
    """A fresh inner point at (x, y) with velocity (vx, vy) at time t in a free slot (all
    flags cleared); returns the slot, or -1 if none is free (an anomaly)."""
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
    ipt[i, KIND] = INNER
    fpt[i, PTE] = INF
    set_rim(i, t, fp, fpt)
    return i


@_jit
def delete(i, ipt, hkey, hid, hpos, cnt, freel):
    """Free slot i (its point joins the implicit bath)."""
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


# ---- the backward replay ------------------------------------------------------------------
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
    tabs = t + fs[S_ORIGIN]
    R = fp[P_RIN]
    hb = fp[P_HALFBOX]
    shx = fs[S_SHIFTX]
    shy = fs[S_SHIFTY]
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
            Tb1 = epochs[(ee + 1) % kb, EP_T0]
            if vabs * (tabs - Tb1) > horizon:
                break
        kb0 = eb % kb
        Tb0 = epochs[kb0, EP_T0]
        if Tb1 > Tb0:
            rb = R + epochs[kb0, EP_RAD]
            if closest2(x, y, vx, vy, v2, epochs[kb0, EP_X] - shx, epochs[kb0, EP_Y] - shy,
                         Tb0 - tabs, Tb1 - tabs) >= rb * rb:
                continue
        for e in range(ee, eb - 1, -1):
            k = e % kb
            T0 = epochs[k, EP_T0]
            T1 = tabs - 1e-7 if e == ne - 1 else epochs[(e + 1) % kb, EP_T0]
            if T1 <= T0:
                continue
            if closest2(x, y, vx, vy, v2, epochs[k, EP_X] - shx, epochs[k, EP_Y] - shy,
                         T0 - tabs, T1 - tabs) < R * R:
                first = ne - 1 - e
    if first < 0:
        if older and vabs * (tabs - epochs[(e_lo + 1) % kb, EP_T0]) <= horizon:
            k = e_lo % kb
            T0 = epochs[k, EP_T0]
            px = x + vx * (T0 - tabs) - (epochs[k, EP_X] - shx)
            py = y + vy * (T0 - tabs) - (epochs[k, EP_Y] - shy)
            if abs(px) < hb and abs(py) < hb:
                acc[A_LOOKBACK] += 1.0
        return False
    state = FREE
    tdel = INF
    for j in range(first, -1, -1):
        k = (ne - 1 - j) % kb
        T0 = epochs[k, EP_T0]
        if j == 0:
            # the current epoch, up to just before t (the candidate itself enters R at t,
            # or is placed in R at a re-centring at t = T0)
            T1 = tabs - 1e-7
            if T1 <= epochs[k, EP_T0]:
                break
        else:
            T1 = epochs[(ne - j) % kb, EP_T0]
        cx = epochs[k, EP_X] - shx
        cy = epochs[k, EP_Y] - shy
        tin, tout = chord(x, y, vx, vy, cx, cy, R, tabs)
        inside = tin < T0 and T0 < tout
        if j == first:
            if inside:
                state = INNER
            if j == nchk - 1 and older:
                acc[A_LOOKBACK] += 1.0
        elif state == INNER and not inside:
            state = ESCAPEE
            tdel = wall_after(x, y, vx, vy, tabs, T0, cx, cy, hb)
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
                    tdel = wall_after(x, y, vx, vy, tabs, tout, cx, cy, hb)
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
def push_epoch(t, fs, cnt, epochs):
    """Start an epoch at the current centre: its row (centre, start time), the radius of
    its block (max distance of the block's centres from its first one), and S_REACH, a
    bound on max |c_e - c| over the scanned epochs (bounds the scan of tracked_before)."""
    kb = epochs.shape[0]
    e = cnt[C_NEPOCH]
    k = e % kb
    cx = fs[S_SHIFTX]
    cy = fs[S_SHIFTY]
    epochs[k, EP_X] = cx
    epochs[k, EP_Y] = cy
    epochs[k, EP_T0] = t + fs[S_ORIGIN]
    epochs[k, EP_RAD] = 0.0
    k0 = k - k % BLOCK
    d = math.sqrt((cx - epochs[k0, EP_X]) ** 2 + (cy - epochs[k0, EP_Y]) ** 2)
    if d > epochs[k0, EP_RAD]:
        epochs[k0, EP_RAD] = d
    cnt[C_NEPOCH] = e + 1
    qn = e // BLOCK
    reach = 0.0
    for q in range(max(0, qn - kb // BLOCK + 1), qn + 1):
        k0 = (q * BLOCK) % kb
        d = math.sqrt((epochs[k0, EP_X] - cx) ** 2 + (epochs[k0, EP_Y] - cy) ** 2) + epochs[k0, EP_RAD]
        if d > reach:
            reach = d
    fs[S_REACH] = reach



@_jit
def poisson(lam, rng):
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


@_inline
def rand_exp(rng):
    """Standard exponential variate, -ln U."""
    return -math.log(rand_open(rng))


@_inline
def uniform_in_disk(R, rng):
    """A point uniform in the disk of radius R about the origin: r = R sqrt(U), angle 2 pi U."""
    rr = R * math.sqrt(rand_open(rng))
    ph = 2.0 * math.pi * rand_open(rng)
    return rr * math.cos(ph), rr * math.sin(ph)


@_inline
def fill_mean(fp):
    """Mean number of bath points in R: n pi R_in^2."""
    return fp[P_DENS] * math.pi * fp[P_RIN] * fp[P_RIN]


# ---- fresh equilibrium points -------------------------------------------------------------
@_jit
def admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs):
    """A fresh equilibrium candidate (injected at the boundary of R, or filled in at a
    re-centring) becomes an inner point unless its backward path is tracked; returns
    whether it was admitted."""
    if tracked_before(x, y, vx, vy, t, fs, fp, acc, cnt, epochs):
        return False
    i = new_point(x, y, vx, vy, t, fp, acc, fpt, ipt, cnt, freel)
    if i >= 0:
        wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
        schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    return True


@_jit
def inject(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng, reem):
    """One Poisson injection attempt at the boundary of R (equilibrium inward flux): entry
    angle uniform, inward normal speed sqrt(-2 (T/m) ln U) (flux-weighted), tangential
    N(0, T/m); the first ``reem`` rows keep the drawn (v_n, v_t)."""
    R = fp[P_RIN]
    sig = math.sqrt(fp[P_T] / fp[P_M])
    phi = 2.0 * math.pi * rand_open(rng)
    ex = math.cos(phi)
    ey = math.sin(phi)
    vn = sig * math.sqrt(-2.0 * math.log(rand_open(rng)))
    vt = sig * rand_normal(rng)
    acc[A_INJ] += 1.0
    k = int(acc[A_REEMN])
    if k < reem.shape[0]:
        reem[k, 0] = vn
        reem[k, 1] = vt
        acc[A_REEMN] += 1.0
    x = R * ex
    y = R * ey
    vx = -vn * ex - vt * ey
    vy = -vn * ey + vt * ex
    if not admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt,
                 freel, epochs):
        acc[A_INJREJ] += 1.0


@_inline
def init_points(fs, fp, acc, fpt, ipt, alist, apos, cnt, freel, epochs, rng):
    """Equilibrium start of the tracked bath: a Poisson sample of points uniform in R with
    Maxwellian velocities (the rest of the bath is implicit and at equilibrium), the
    needle at the origin with angle S_TH; the first epoch starts; the first injection time
    is drawn (before the points)."""
    T = fp[P_T]
    R = fp[P_RIN]
    sig = math.sqrt(T / fp[P_M])
    fs[S_RATE] = fp[P_DENS] * 2.0 * math.pi * R * sig / math.sqrt(2.0 * math.pi)
    fs[S_TINJ] = rand_exp(rng) / fs[S_RATE]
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
    push_epoch(0.0, fs, cnt, epochs)
    cs = math.cos(fs[S_TH])
    sn = math.sin(fs[S_TH])
    npois = poisson(fill_mean(fp), rng)
    for _ in range(npois):
        x, y = uniform_in_disk(R, rng)
        i = new_point(x, y, sig * rand_normal(rng), sig * rand_normal(rng), 0.0, fp, acc, fpt,
                      ipt, cnt, freel)
        if i < 0:
            continue
        place_at_start(i, x, y, cs, sn, fp, ipt, alist, apos, cnt)


@_jit
def recentre(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt, freel, epochs, rng):
    """Move the centre c (window, R, confinement disk) onto the needle centre; a new epoch.

    Events are relative to the needle and the wake-up test has no square here, so the
    shift leaves every planned event valid (and the excess displacement S_EXC counting)
    except the times at which points leave R, which moved: inner points now outside R
    become escapees, escapees inside it inner points, and the others get their re-entry
    time into the new R. Then the part of the new R outside the old one is filled with a
    Poisson sample of equilibrium points (``admit``)."""
    sx, sy = shift_origin(t, fs, acc)
    push_epoch(t, fs, cnt, epochs)
    conf_time(fs, fp)
    R2 = fp[P_RIN] * fp[P_RIN]
    for m in range(cnt[C_NLIVE]):
        i = freel[m, F_LIVE]
        kind = ipt[i, KIND]
        advance_point(i, t, fpt)
        fpt[i, PX] -= sx
        fpt[i, PY] -= sy
        r2 = fpt[i, PX] ** 2 + fpt[i, PY] ** 2
        if kind == INNER:
            if r2 > R2:
                acc[A_LEAVE] += 1.0
                to_escapee(i, t, fp, fpt, ipt, alist, apos, cnt)
                entry_time(i, t, fp, fpt)
                schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
            else:
                set_rim(i, t, fp, fpt)
                # the planned event stands unless it was leaving the old R, or the new
                # exit comes first (the contact and wake-up searches stop at the exit)
                if ipt[i, EVT] == EV_WALL or fpt[i, PTW] < hkey[hpos[i]]:
                    schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        elif r2 < R2:
            reenter(i, t, acc, fp, fpt, ipt)
            wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
            schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
        else:
            # other escapees keep their wall time (a time, unchanged by the shift), but the
            # line of one that left an earlier R may enter the new one before that
            old = fpt[i, PTE]
            entry_time(i, t, fp, fpt)
            if fpt[i, PTE] != old:
                schedule_slot(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    # fill the part of the new R outside the old one (old centre at (-sx, -sy))
    R = fp[P_RIN]
    sig = math.sqrt(fp[P_T] / fp[P_M])
    npois = poisson(fill_mean(fp), rng)
    for _ in range(npois):
        x, y = uniform_in_disk(R, rng)
        if (x + sx) ** 2 + (y + sy) ** 2 <= R2:
            continue
        vx = sig * rand_normal(rng)
        vy = sig * rand_normal(rng)
        acc[A_FILL] += 1.0
        if not admit(x, y, vx, vy, t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, alist, apos, cnt,
                     freel, epochs):
            acc[A_FILLREJ] += 1.0
    acc[A_RECENTRE] += 1.0


@_inline
def rebase(t0, fs, fpt):
    """The implicit far bath's own times, after ``_schedule.rebase`` shifted the origin of
    time to t0: the next injection and the escapees' re-entry times."""
    fs[S_TINJ] -= t0
    for k in range(fpt.shape[0]):
        fpt[k, PTE] -= t0


@_jit
def sample_bath(tb, fs, fp, ip, acc, fpt, bath, barea, cnt, freel, epochs, rng_mc):
    """One sample at time tb of the bath around the needle over whole annuli r < P_RMAX
    (``bath[k]``: points and their kinetic energy in annulus k; ``barea[k]`` gains its area).

    The tracked points (inner points, which are the whole bath inside R, and escapees)
    are counted. The rest of the bath outside R is the untracked equilibrium field, whose
    density at (x, v) is n f_M(v) when ``tracked_before`` says the line is untracked and 0
    otherwise: it is integrated by Monte Carlo, P_NMC candidates uniform in the disk
    r < P_RMAX with Maxwellian velocities, each candidate outside R that the test accepts
    standing for n pi P_RMAX^2 / P_NMC points (unbiased; its own stream ``rng_mc``, so the
    dynamics does not depend on whether the profile is sampled). Counting only the inner
    points, each annulus normalised by its area inside R, would be biased: the centre of R
    is a past position of the needle, and the bath is not uniform around where the needle
    was.
    """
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
    R2 = fp[P_RIN] * fp[P_RIN]
    nmc = int(fp[P_NMC])
    w = fp[P_DENS] * math.pi * rmax * rmax / nmc
    sig = math.sqrt(fp[P_T] / m)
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
    acc[A_BATHN] += 1.0
