"""The explicit far bath of the MD (numba): every bath point of the window is simulated.

Private module; the event loop is ``_events.run``. The window is the square
[-B/2, B/2]^2 around its centre; the needle centre is confined to the square
|X|, |Y| <= W = B/4 around it (``conf_time``), and the window is re-centred on the needle
when it leaves (``recentre``), so the needle never comes near a wall however far it
drifts. A point's PTW is the time it reaches a wall, where it is re-emitted (thermal
walls, docs/physics.md "Explicit event-driven MD": flux-weighted inward normal component, Gaussian tangential one) or
reflected (specular walls) (``wall_hit``).
"""

from __future__ import annotations

import math

from needlebath._numba import jit
from needlebath._rng import normal_box_muller as rand_normal
from needlebath._rng import uniform_open as rand_open

from ._layout import (A_BATHN, A_EWALL, A_PXW, A_PYW, A_RECENTRE, A_WALLS, CONT, HIT, I_NRB, I_NX,
                      I_WALLS, NPI, PT, PTC, PVX, PVY, PX, PY, P_HALFBOX, P_M, P_RMAX, P_T,
                      S_EXC, S_TH, WALLID)
from ._schedule import (advance_point, conf_time, exc_time, needle_at, place_at_start, schedule,
                        set_wall, shift_origin)

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


@_inline
def maxwell(i, fp, fpt, rng):
    """A Maxwellian velocity at the bath temperature for point i: each component N(0, T/m)."""
    sig = math.sqrt(fp[P_T] / fp[P_M])
    fpt[i, PVX] = sig * rand_normal(rng)
    fpt[i, PVY] = sig * rand_normal(rng)


@_inline
def init_points(fs, fp, fpt, ipt, alist, apos, cnt, rng):
    """Equilibrium start of the bath: every point uniform in the window with a Maxwellian
    velocity (the needle at the origin with angle S_TH)."""
    hb = fp[P_HALFBOX]
    cs = math.cos(fs[S_TH])
    sn = math.sin(fs[S_TH])
    for i in range(fpt.shape[0]):
        fpt[i, PX] = hb * (2.0 * rand_open(rng) - 1.0)
        fpt[i, PY] = hb * (2.0 * rand_open(rng) - 1.0)
        maxwell(i, fp, fpt, rng)
        fpt[i, PT] = 0.0
        fpt[i, PTC] = 0.0
        for k in range(NPI):
            ipt[i, k] = 0
        apos[i] = -1
        place_at_start(i, fpt[i, PX], fpt[i, PY], cs, sn, fp, ipt, alist, apos, cnt)


@_jit
def reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos):
    """Every point moved to t, its wall time and its next event planned anew."""
    for i in range(fpt.shape[0]):
        advance_point(i, t, fpt)
        set_wall(i, t, fp, fpt, ipt)
        schedule(i, t, fs, fp, fpt, ipt, hkey, hid, hpos)


@_jit
def reemission(ip, rng, sig):
    """Speeds (v_n, v_t) a thermal wall re-emits a point with: the inward normal component
    flux-weighted, v_n = sig sqrt(-2 ln U) (density ~ v_n exp(-m v_n^2/2T)), the tangential
    one v_t = sig N(0, 1), sig = sqrt(T/m). (0, 0) with specular walls (nothing drawn)."""
    if ip[I_WALLS] == 0:
        vn = sig * math.sqrt(-2.0 * math.log(rand_open(rng)))
        vt = sig * rand_normal(rng)
        return vn, vt
    return 0.0, 0.0


@_jit
def wall_hit(i, fp, ip, acc, fpt, ipt, vn, vt):
    """Point i reaches the wall WALLID: placed on it (the other coordinate clamped into the
    window), then re-emitted inwards with the normal and tangential speeds (vn, vt) of
    ``reemission`` (thermal walls) or reflected (specular walls). acc records the momentum
    and energy the walls give; the recollision and contact flags are cleared. The caller
    plans the point's next wall and event."""
    hb = fp[P_HALFBOX]
    m = fp[P_M]
    acc[A_WALLS] += 1.0
    vx0 = fpt[i, PVX]
    vy0 = fpt[i, PVY]
    wid = ipt[i, WALLID]
    # coordinate and velocity component normal (n) and tangential (t) to the wall
    pn, pt, vn_, vt_ = (PX, PY, PVX, PVY) if wid == 0 else (PY, PX, PVY, PVX)
    s = 1.0 if fpt[i, vn_] > 0.0 else -1.0
    fpt[i, pn] = s * hb
    if fpt[i, pt] > hb:
        fpt[i, pt] = hb
    elif fpt[i, pt] < -hb:
        fpt[i, pt] = -hb
    if ip[I_WALLS] == 0:
        fpt[i, vn_] = -s * vn
        fpt[i, vt_] = vt
    else:
        fpt[i, vn_] = -fpt[i, vn_]
    acc[A_PXW] += m * (fpt[i, PVX] - vx0)
    acc[A_PYW] += m * (fpt[i, PVY] - vy0)
    acc[A_EWALL] += 0.5 * m * (fpt[i, PVX] ** 2 + fpt[i, PVY] ** 2 - vx0 * vx0 - vy0 * vy0)
    ipt[i, HIT] = 0
    ipt[i, CONT] = 0


@_inline
def _wrap(x, hb):
    """x moved by one box side 2 hb into [-hb, hb] if it is outside, and whether it moved."""
    if x > hb:
        return x - 2.0 * hb, True
    if x < -hb:
        return x + 2.0 * hb, True
    return x, False


@_jit
def recentre(t, fs, fp, ip, acc, fpt, ipt, hkey, hid, hpos, rng):
    """Shift the window (and the origin of coordinates) onto the needle centre.

    The bath far from the needle is homogeneous: points left outside the new window are
    moved by one box side into the newly covered strip (which has the same shape) with a
    fresh Maxwellian velocity (thermal walls) or their own velocity (specular walls, so
    that energy and momentum stay exactly conserved). Only points at least B/2 - W >= B/4
    from the needle are moved, far from any correlation with it. Every point is planned
    anew.
    """
    sx, sy = shift_origin(t, fs, fp, acc)
    hb = fp[P_HALFBOX]
    for i in range(fpt.shape[0]):
        advance_point(i, t, fpt)
        x, moved_x = _wrap(fpt[i, PX] - sx, hb)
        y, moved_y = _wrap(fpt[i, PY] - sy, hb)
        fpt[i, PX] = x
        fpt[i, PY] = y
        if moved_x or moved_y:
            ipt[i, HIT] = 0
            ipt[i, CONT] = 0
            if ip[I_WALLS] == 0:
                maxwell(i, fp, fpt, rng)
    acc[A_RECENTRE] += 1.0
    conf_time(fs, fp)
    fs[S_EXC] = 0.0
    reschedule(t, fs, fp, fpt, ipt, hkey, hid, hpos)
    exc_time(fs, fp)


@_jit
def sample_bath(tb, fs, fp, ip, acc, fpt, bath, bathx):
    """One sample at time tb of the bath around the needle (``bath[k]``: points and their
    kinetic energy in annulus k of width P_RMAX / I_NRB) and across the window
    (``bathx[j]``: the same in slab j of width B / I_NX along x)."""
    xn, yn, th = needle_at(fs, tb)
    nr = ip[I_NRB]
    rmax = fp[P_RMAX]
    hb = fp[P_HALFBOX]
    nx = ip[I_NX]
    m = fp[P_M]
    for i in range(fpt.shape[0]):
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
