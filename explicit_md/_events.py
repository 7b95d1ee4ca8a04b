"""The MD's event loop and its start (numba): one hard needle, non-interacting bath
points, a window that follows the needle.

Private module; the public wrapper is :class:`explicit_md.Replica`, which owns the arrays
(layout in ``_layout``) and runs :func:`run` in chunks. The far bath is a compile-time
choice, as the DSMC's rate is: the kernels that depend on it take one flag per far-bath
mode, ``explicit`` (``_bath_explicit``: every point of the window) and ``implicit``
(``_bath_implicit``: only the points inside the needle's disk or that have touched the
needle, the needle-disk bath), the flag of the mode that
runs 1 and the others None. numba prunes the branches ``if <flag> is not None`` of the
modes whose flag is None when it compiles, so each mode runs its own specialised machine
code and no other mode's kernel is compiled for it.

The loop takes the earliest of the next point event (the top of the heap, ``_heap``; the
events are planned by ``_schedule``) and the next global event (``_next_global``: stop
time, needle histogram sample, bath profile sample, a fresh entry into the needle's disk
(implicit), re-plan of every point, re-centring of the window). A point event is one of
``_layout``'s EV_*: a wall (re-emission; implicit: deletion), a wake-up, an entry into or
exit from the needle's disk (implicit: an untouched point is forgotten there) or the
active zone, a resumed contact search, or a contact (``collide``, docs/physics.md "Collision rule"
rule), after which every active point is re-examined.
"""

from __future__ import annotations

import math

from needlebath._contact import contact_impulse, contact_lever
from needlebath._numba import jit
from needlebath._rng import normal_box_muller as rand_normal
from needlebath._rng import uniform_open as rand_open

from . import _bath_explicit, _bath_implicit
from ._heap import heap_reset
from ._layout import (ACT, A_ANOM, A_COLL, A_CONTACT, A_EVENTS, A_HISTN, A_NOTAPP, A_RECOLL,
                      A_REEMN, A_REG, A_RESCAN, A_WAKES, A_WALLS, CONT, C_NACT, C_NFREE, C_NIN, EVT,
                      EV_CONTACT, EV_DEACT, EV_ENTER, EV_EXIT, EV_RESCAN, EV_WAKE, EV_WALL, G_BATH,
                      G_ENTRY, G_HIST, G_RECENTRE, G_REPLAN, G_STOP, HIT, IND, I_BATH, I_HIST,
                      I_MARGIN, I_NBIN, I_WALLS, PHIT, PTC, PVX, PVY, PX, PY, P_ALPHA, P_CAP0,
                      P_DTB, P_DTS, P_HALF, P_HVMAX, P_HWMAX, P_I, P_M, P_REBASE, P_T, P_VC, SIDE,
                      S_CAP, S_EXC, S_OM, S_ORIGIN, S_SHIFTX, S_SHIFTY, S_T, S_TBATH, S_TCONF, S_TEXC,
                      S_TENTRY, S_TH, S_TN, S_TSAMP, S_VX, S_VY, S_X, S_Y)
from ._schedule import (advance_needle, advance_point, conf_time, deactivate, disk_entered,
                        disk_left, exc_time, rebase, schedule, set_wall, update_cap, wake_now)

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


# ---- the contact and the needle samples ---------------------------------------------------
@_jit
def collide(i, t, fs, fp, acc, fpt, ipt):
    """Needle-point collision at time t (docs/physics.md "Collision rule", paper eq 7).

    The shared rule (``needlebath._contact.contact_impulse``) with the collapse
    regularisation v_c = P_VC: the pair leaves with normal speed max(alpha |g|, v_c), so on
    the leading face of a turning needle the geometric bouncing sequence ends, after
    log(v_c/|g|)/log(alpha) bounces, in elastic *hops* of normal speed v_c, which converge to
    frictionless sliding contact (bead on a rotating rod) as v_c -> 0; every hop lasts at
    least ~ 2 v_c / D2, so the run cannot stall. The energy this adds (grazing contacts with
    |g| < v_c) vanishes as v_c -> 0. Hops are counted apart from collisions (A_REG); a
    collision with a point that hit the needle since its last wall is a recollision; the
    time between a contact leaving slower than v_c and the next is contact time.
    """
    advance_needle(t, fs, fp, acc)
    advance_point(i, t, fpt)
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
    # approach speed side * g (a roundoff-level contact with side * g <= 0 is processed with
    # zero approach speed), separation speed max(alpha side g, v_c) for alpha < 1
    J, gout, hop, not_approaching = contact_impulse(g, side, lam, fp[P_ALPHA], vc, m, inertia)
    if not_approaching:
        acc[A_NOTAPP] += 1.0
    fs[S_VX] += J * nx
    fs[S_VY] += J * ny
    fs[S_OM] += lam * J / inertia
    fpt[i, PVX] -= J * nx / m
    fpt[i, PVY] -= J * ny / m
    ipt[i, PHIT] = 1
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
def hist_sample(ts, fs, fp, ip, acc, hist, hmom):
    """One sample at time ts of the needle's normal velocity v.n, axial velocity v.u and
    omega: ``hist[k]`` counts it in I_NBIN bins over [-P_HVMAX, P_HVMAX] (omega:
    P_HWMAX), ``hmom[k]`` adds x^2 and x^4."""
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


# ---- what depends on the far bath ---------------------------------------------------------
@_inline
def reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit):
    """Every point whose events depend on the needle moved to t and planned anew."""
    if explicit is not None:
        _bath_explicit.reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos)
    if implicit is not None:
        _bath_implicit.reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel)


@_jit
def replan(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit):
    """Re-plan every point with a speed cap adapted to the needle's measured speed.

    The wake-up times are valid as long as the needle's displacement since they were
    planned exceeds cap * elapsed by less than the slack; the excess is integrated
    exactly (|V| is constant between collisions) and a re-plan resets it.
    """
    update_cap(t, fs, fp, acc)
    reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit)
    exc_time(fs, fp)


@_inline
def _next_global(fs, tstop, hist_on, bath_on, implicit):
    """The earliest global event (time, G_*); a tie goes to the earlier G_* of ``_layout``."""
    tg = tstop
    g = G_STOP
    if hist_on and fs[S_TSAMP] < tg:
        tg = fs[S_TSAMP]
        g = G_HIST
    if bath_on and fs[S_TBATH] < tg:
        tg = fs[S_TBATH]
        g = G_BATH
    if implicit is not None:
        if fs[S_TENTRY] < tg:
            tg = fs[S_TENTRY]
            g = G_ENTRY
    if fs[S_TEXC] < tg:
        tg = fs[S_TEXC]
        g = G_REPLAN
    if fs[S_TCONF] < tg:
        tg = fs[S_TCONF]
        g = G_RECENTRE
    return tg, g


# ---- the loop -----------------------------------------------------------------------------
@_jit
def run(fs, fp, ip, acc, cnt, points, heap, disk, samples, streams, target, t_stop, max_events,
        explicit, implicit):
    """Run the event loop until ``target`` more needle collisions, or time ``t_stop`` (in
    the absolute time of the run).

    Parameters
    ----------
    fs, fp, ip, acc, cnt : numpy.ndarray
        The needle and the global event times, the parameters, the accumulators and the
        list sizes (``_layout``).
    points : _layout.Points
    heap : _layout.Heap
    disk : _layout.DiskBath
        The implicit mode's slot lists and rings (the explicit mode passes empty arrays).
    samples : _layout.Samples
        ``slabs`` and ``reemitted`` are the explicit mode's, ``area`` the implicit mode's.
    streams : _layout.Streams
        ``profile`` is the implicit mode's.
    target : float
        Needle collisions to run (hops not counted).
    t_stop : float
        Absolute time of the run at which to stop (units of L sqrt(M/T) at T = 1).
    max_events : int
        Point events allowed.
    explicit, implicit : int or None
        The far-bath flags (module docstring): 1 for the mode that runs, None for the other.

    Returns
    -------
    int
        0 (target reached), 1 (t_stop reached), -1 (``max_events`` point events done) or,
        in the implicit mode, -2 (fewer free slots than I_MARGIN: grow the arrays and call
        again) or -3 (the next flight pushed would drop one younger than the horizon of the
        backward check: double the ring of flights and call again).

    Notes
    -----
    The point events are handled here, calling the same kernels for the same work whatever
    the mode: a call between compiled functions costs atomic reference-count updates of
    the arrays it passes, so no handler adds a level of calls to the hot path, and the
    kernels of the hot path take the arrays they read, not their groups.
    """
    # every array taken out of its group once: reading a group's field makes a new
    # reference (an atomic count update), too dear inside the loop
    fpt, ipt, alist, apos = points
    hkey, hid, hpos = heap
    freel, epochs, flights = disk
    hist, hmom, radial, slabs, area, reem = samples
    rng, rng_mc = streams
    start = acc[A_COLL]
    events = 0
    if implicit is not None:
        # the ring of flights changes at a push and its horizon at a fresh entry: each is
        # followed by this test, so the next push never drops a flight the checks may need
        if _bath_implicit.ring_short(fs, cnt, flights):
            return -3
    hist_on = ip[I_HIST] != 0
    bath_on = ip[I_BATH] != 0
    sig = math.sqrt(fp[P_T] / fp[P_M])  # thermal speed of a bath point per component
    status = 0
    while True:
        if implicit is not None:
            if cnt[C_NFREE] < ip[I_MARGIN]:
                status = -2
                break
        tstop = t_stop - fs[S_ORIGIN]
        te = hkey[0]
        tg, g = _next_global(fs, tstop, hist_on, bath_on, implicit)
        if tg <= te:
            if g == G_STOP:
                fs[S_T] = tstop
                status = 1
                break
            fs[S_T] = tg
            if g == G_HIST:
                hist_sample(tg, fs, fp, ip, acc, hist, hmom)
                fs[S_TSAMP] += fp[P_DTS]
            elif g == G_BATH:
                if explicit is not None:
                    _bath_explicit.sample_bath(tg, fs, fp, ip, acc, fpt, radial, slabs)
                if implicit is not None:
                    _bath_implicit.sample_bath(tg, fs, fp, ip, acc, cnt, fpt, disk, samples,
                                               rng_mc)
                fs[S_TBATH] += fp[P_DTB]
            elif g == G_ENTRY:
                if implicit is not None:
                    x, y, ux, uy, touched = _bath_implicit.fresh_entry(tg, fs, fp, ip, acc, cnt,
                                                                       epochs, flights, rng)
                    if not touched:
                        i = _bath_implicit.track_entry(x, y, ux, uy, tg, fs, fp, acc, cnt, fpt,
                                                       ipt, alist, apos, freel)
                        if i >= 0:
                            schedule(i, tg, fs, fp, fpt, ipt, hkey, hid, hpos)
                    _bath_implicit.draw_entry(tg, fs, fp, acc, rng)
                    if _bath_implicit.ring_short(fs, cnt, flights):
                        status = -3
                        break
            elif g == G_REPLAN:
                replan(tg, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit)
            else:
                if explicit is not None:
                    _bath_explicit.recentre(tg, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, rng)
                if implicit is not None:
                    _bath_implicit.recentre(tg, fs, fp, acc, cnt, points, heap, disk)
            continue
        events += 1
        if events > max_events:
            status = -1
            break
        i = hid[0]
        t = te
        fs[S_T] = t
        ev = ipt[i, EVT]
        advance_point(i, t, fpt)
        again = True  # plan point i's next event after the handler
        if ev == EV_WALL:
            if explicit is not None:
                vn, vt = _bath_explicit.reemission(ip, rng, sig)
                if ip[I_WALLS] == 0:  # the first rows of reem keep the re-emitted speeds
                    k = int(acc[A_REEMN])
                    if k < reem.shape[0]:
                        reem[k, 0] = vn
                        reem[k, 1] = vt
                        acc[A_REEMN] += 1.0
                _bath_explicit.wall_hit(i, fp, ip, acc, fpt, ipt, vn, vt)
                set_wall(i, t, fp, fpt, ipt)
            if implicit is not None:
                # a touched point: the window wall re-emits a fresh line (the implicit bath's)
                acc[A_WALLS] += 1.0
                _bath_implicit.delete(i, ipt, hkey, hid, hpos, alist, apos, cnt, freel)
                again = False
        elif ev == EV_WAKE:
            acc[A_WAKES] += 1.0
            wake_now(i, t, fs, fp, fpt, ipt, alist, apos, cnt)
        elif ev == EV_DEACT:
            ipt[i, ACT] = 0
            ipt[i, IND] = 0
            ipt[i, CONT] = 0
            cnt[C_NACT] = deactivate(i, alist, apos, cnt[C_NACT])
        elif ev == EV_ENTER:
            disk_entered(i, t, fs, fp, acc, fpt, ipt, cnt)
        elif ev == EV_EXIT:
            disk_left(i, acc, fpt, ipt, cnt)
            if implicit is not None:
                if _bath_implicit.forget(i, ip, acc, ipt, hkey, hid, hpos, alist, apos, cnt, freel):
                    again = False
        elif ev == EV_RESCAN:
            acc[A_RESCAN] += 1.0
        elif ev == EV_CONTACT:
            again = False
            collide(i, t, fs, fp, acc, fpt, ipt)
            set_wall(i, t, fp, fpt, ipt)
            conf_time(fs, fp)
            exc_time(fs, fp)
            if implicit is not None:
                # a new flight: in the ring of the backward check, and a new entry rate
                _bath_implicit.push_flight(t, fs, cnt, flights)
                _bath_implicit.draw_entry(t, fs, fp, acc, rng)
            if ipt[i, ACT] == 0:
                schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
            # the needle's velocity changed: every active point is re-examined
            for k in range(cnt[C_NACT]):
                schedule(alist[k], t, fs, fp, fpt, ipt, hkey, hid, hpos)
            if t > fp[P_REBASE]:
                rebase(t, fs, fpt, hkey)
                if implicit is not None:
                    _bath_implicit.rebase(t, fs)
            if acc[A_COLL] - start >= target:
                status = 0
                break
            if implicit is not None:
                if _bath_implicit.ring_short(fs, cnt, flights):
                    status = -3
                    break
        else:
            acc[A_ANOM] += 1.0
        if again:
            schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)
    acc[A_EVENTS] += events
    return status


@_jit
def set_needle(vx, vy, om, fs, fp, acc, cnt, points, heap, disk, rng, explicit, implicit):
    """Give the needle a new velocity at the current time S_T and plan every point anew.

    The implicit mode plans by a re-plan, which also sets the speed cap from the needle's
    measured speed, and starts a new flight and draws the next fresh entry for the new
    velocity.

    Parameters
    ----------
    vx, vy : float
        Velocity of the needle centre (L per time unit).
    om : float
        Angular velocity (rad per time unit).
    fs, fp, acc, cnt : numpy.ndarray
        The needle, the parameters, the accumulators, the list sizes (``_layout``).
    points : _layout.Points
    heap : _layout.Heap
    disk : _layout.DiskBath
    rng : numpy.ndarray
        The dynamics' generator state (uint64[4]).
    explicit, implicit : int or None
        The far-bath flags (module docstring).
    """
    fpt, ipt, alist, apos = points
    hkey, hid, hpos = heap
    freel = disk.slots
    t = fs[S_T]
    advance_needle(t, fs, fp, acc)
    fs[S_VX] = vx
    fs[S_VY] = vy
    fs[S_OM] = om
    fs[S_EXC] = 0.0
    conf_time(fs, fp)
    if explicit is not None:
        _bath_explicit.reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos)
        exc_time(fs, fp)
    if implicit is not None:
        _bath_implicit.push_flight(t, fs, cnt, disk.flights)
        _bath_implicit.draw_entry(t, fs, fp, acc, rng)
        replan(t, fs, fp, acc, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit)


# ---- the start ----------------------------------------------------------------------------
@_jit
def init(fs, fp, acc, cnt, points, heap, disk, rng, explicit, implicit):
    """Equilibrium start: the needle at the origin with a Maxwellian velocity and angular
    velocity at the bath temperature (V ~ N(0, T/M) per component, theta uniform,
    omega ~ N(0, T/I)), the bath points of the far-bath mode (``init_points``), every
    event planned.

    Parameters
    ----------
    fs, fp, acc, cnt : numpy.ndarray
        The needle (written), the parameters (set by the Replica), the accumulators, the
        list sizes (``_layout``).
    points : _layout.Points
    heap : _layout.Heap
    disk : _layout.DiskBath
        The implicit mode's slot lists and rings (empty in the explicit mode).
    rng : numpy.ndarray
        The dynamics' generator state (uint64[4]), advanced.
    explicit, implicit : int or None
        The far-bath flags (module docstring).
    """
    fpt, ipt, alist, apos = points
    hkey, hid, hpos = heap
    freel = disk.slots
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
    fs[S_SHIFTX] = 0.0
    fs[S_SHIFTY] = 0.0
    heap_reset(hkey, hid, hpos)
    cnt[C_NACT] = 0
    cnt[C_NIN] = 0
    if explicit is not None:
        _bath_explicit.init_points(fs, fp, fpt, ipt, alist, apos, cnt, rng)
    if implicit is not None:
        _bath_implicit.init_points(fs, fp, acc, cnt, points, disk, rng)
    conf_time(fs, fp)
    reschedule(0.0, fs, fp, fpt, ipt, hkey, hid, hpos, cnt, freel, explicit, implicit)
    exc_time(fs, fp)
