"""Rung 2 of the ladder, the contact operator: numba kernels of the DSMC of the paper's
homogeneous Boltzmann equation for one needle, solved exactly. Each collision is one
contact with a fresh thermal point, which is then forgotten; rung 3
(:mod:`needlebath.dsmc.encounter`, the exact dilute limit) drops that approximation.

Private: the public entry points are :func:`needlebath.dsmc.run` and
:func:`needlebath.dsmc.relax`, which validate their inputs. The kernels are held to the
plain reference :mod:`needlebath.reference.dsmc` statistically.

The needle's state is its velocity v = (vx, vy), angular velocity omega and orientation
theta (axis u = (cos theta, sin theta), normal u_perp = (-sin theta, cos theta)). Reduced
units M = L = 1. The bath enters only through its Maxwellian flux: a bath point hits the
needle at signed distance lambda from the centre, with normal velocity Y ~ N(0, T/m), at
rate density n |g| dlambda (both faces summed), g = v.u_perp + lambda omega - Y.

Exact method (Lewis-Shedler thinning; docs/physics.md "DSMC of the homogeneous Boltzmann equation"). Between collisions v and omega
are constant but theta turns, so the collision rate changes during a free flight. Since
E|w - Y| <= |w| + |Y| and |v.u_perp + lambda omega| <= |v| + |lambda||omega| =: B(lambda),
the candidate intensity

    n * (B(lambda) + |Y|) phi(Y) dlambda dY,    total  n (L|v| + L^2|omega|/4 + L E|Y|),

bounds the true one at all times of the flight. It is sampled as a mixture of three parts:
(lambda uniform, Y Gaussian) with weight L|v|, (|lambda| with density ~ |lambda|, Y Gaussian)
with weight L^2|omega|/4 and (lambda uniform, Y with density ~ |Y| phi(Y), a two-sided
Rayleigh) with weight L E|Y|. A candidate at time t is accepted with probability
|g(t)| / (B(lambda) + |Y|); a rejected candidate leaves v and omega unchanged (theta has
still turned). This envelope is tighter than the constant B = |v| + |omega| L/2 of the C
yardstick by |omega| L^2/4 per unit density.

Frozen-rate method (the paper's Sec. "Simulation"; an approximation, never the default):
the waiting time is drawn from the total rate at the start of the flight,
R0 = n int dlambda E|w0(lambda) - Y|, the needle is turned to that time and the collision
(lambda, Y) is drawn from the flux at the new orientation (here exactly, by rejection from
the same envelope).

Time averages are exact: E_T = M v^2/2 and E_R = I omega^2/2 are constant during a flight,
so sum E dt over flights is accumulated at each collision (in units of the bath
temperature T, and so are the bins and histogram-free blocking series). The same flights are spread over
a uniform time grid of width h (bins), whose bin means feed an online Flyvbjerg-Petersen
blocking accumulator (memory O(log N)); with ``histograms`` the state is sampled exactly at
the grid times (theta turned to each grid time).

Kernels take ``frozen`` = None (exact) or 1 (frozen rate): numba prunes the ``frozen is
None`` branch at compile time, so each method gets its own specialised loop. The hot helpers
are inlined at numba IR level (``inline="always"``); sin/cos come from a short Cody-Waite +
polynomial routine (``_sincos``), normal and exponential variates from ziggurats
(:mod:`needlebath._rng`). Compiled code is cached on disk where a cache directory is writable.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._numba import jit
from needlebath._rng import exponential, normal, uniform, uniform_open
from needlebath.scene import L, M

# state: float64 array
S_VX, S_VY, S_OMEGA, S_THETA, S_THETA0, S_TIME, S_BINFILL, S_BINT, S_BINR = range(9)
STATE_SIZE = 9
# params: float64 array
P_N, P_M, P_I, P_ALPHA, P_T, P_H, P_FROZEN, P_HIST, P_VMAX, P_WMAX = range(10)  # P_FROZEN: record only
PARAM_SIZE = 10
# acc: float64 array of time integrals of E_T/T, E_R/T, 1, (E_T/T)^2, (E_R/T)^2
A_ET, A_ER, A_TIME, A_ET2, A_ER2 = range(5)
ACC_SIZE = 5
# counts: int64 array
C_COLL, C_CAND, C_BINS, C_SAMPLES, C_ERROR = range(5)
COUNT_SIZE = 5
#: Error codes left in counts[C_ERROR] (0: none). The kernel stops at the flight concerned.
ERR_NONFINITE = 1  # the state or the envelope rate is not finite (NaN, inf, rate 0)
ERR_CANDIDATES = 2  # more than MAX_CANDIDATES thinning candidates for one flight
#: Thinning candidates allowed for one flight: the mean acceptance is O(1) whenever the
#: state is finite, so this many only happen with a broken state (a NaN g never accepts).
MAX_CANDIDATES = 10**8
#: theta is reduced modulo 2 pi (fmod, exact) once |theta| exceeds this, so _sincos
#: (accurate for |x| < 1e5) always gets a small argument, even when one candidate step
#: turns the needle by more than 1e4 (tiny densities).
THETA_WRAP = 1e4
# blocks: float64 array (series, level, field); series 0 = E_T, 1 = E_R
NSERIES = 2
NLEVELS = 64
B_SUM, B_SUMSQ, B_COUNT, B_PENDING, B_HAS = range(5)
BLOCK_FIELDS = 5
# hist moments: (quantity, [sum x^2, sum x^4])
H_X2, H_X4 = range(2)

_TWO_PI = 2.0 * math.pi
_INF = math.inf
_SQRT_2_OVER_PI = math.sqrt(2.0 / math.pi)
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
# pi/2 split for the Cody-Waite reduction (fdlibm pio2_1, pio2_1t); fdlibm kernel coefficients
_TWO_OVER_PI = 2.0 / math.pi
_PIO2_HI = 1.57079632673412561417e+00
_PIO2_LO = 6.07710050650619224932e-11
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


_jit = jit


# --- physics pieces ------------------------------------------------------------------

@_jit(inline="always")
def _sample_contact(speed, aw, sd, mean_abs_y, rng):
    """Draw (lambda, Y) from the envelope density ~ (|v| + |lambda||omega| + |Y|) phi(Y).

    Returns lambda, Y and the envelope value B(lambda) + |Y| at the draw.
    """
    w1 = L * speed
    w2 = 0.25 * L * L * aw
    w3 = L * mean_abs_y
    u = uniform(rng) * (w1 + w2 + w3)
    if u < w1:
        lam = L * (uniform(rng) - 0.5)
        y = sd * normal(rng)
    elif u < w1 + w2:
        # |lambda| has density 8|lambda|/L^2 on [0, L/2]: |lambda| = (L/2) sqrt(U)
        lam = 0.5 * L * math.sqrt(uniform(rng))
        if uniform(rng) < 0.5:
            lam = -lam
        y = sd * normal(rng)
    else:
        lam = L * (uniform(rng) - 0.5)
        # two-sided Rayleigh: density |y| phi(y) / E|Y|
        y = sd * math.sqrt(-2.0 * math.log(uniform_open(rng)))
        if uniform(rng) < 0.5:
            y = -y
    return lam, y, speed + abs(lam) * aw + abs(y)


@_jit(inline="always")
def _mean_abs_gap_integral(w0, omega, sd):
    """int_{-L/2}^{L/2} E|w0 + lambda omega - Y| dlambda for Y ~ N(0, sd^2).

    Uses the antiderivative H(w) = (w^2 + s^2)(Phi(w/s) - 1/2) + w s phi(w/s) of
    h(w) = E|w - Y| = w (2 Phi(w/s) - 1) + 2 s phi(w/s).
    """
    half = 0.5 * L * omega
    if abs(half) < 1e-4 * sd:
        # midpoint value plus the curvature term h'' = 2 phi(w/s)/s (error O(omega^4))
        z = w0 / sd
        phi = _INV_SQRT_2PI * math.exp(-0.5 * z * z)
        h = w0 * math.erf(z / math.sqrt(2.0)) + 2.0 * sd * phi
        return L * (h + (2.0 * phi / sd) * (omega * L) ** 2 / 24.0)
    a = w0 + half
    b = w0 - half
    za = a / sd
    zb = b / sd
    ha = (a * a + sd * sd) * 0.5 * math.erf(za / math.sqrt(2.0)) + a * sd * _INV_SQRT_2PI * math.exp(-0.5 * za * za)
    hb = (b * b + sd * sd) * 0.5 * math.erf(zb / math.sqrt(2.0)) + b * sd * _INV_SQRT_2PI * math.exp(-0.5 * zb * zb)
    return (ha - hb) / omega


@_jit(inline="always")
def _sincos(x):
    """(sin x, cos x) for |x| < 1e5: Cody-Waite reduction by pi/2 and the fdlibm kernel
    polynomials (error about 1 ulp); about three times faster than math.sin + math.cos."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    z = r * r
    sr = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cr = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    # quadrant q: sin(r + q pi/2), cos(r + q pi/2) by swaps and signs (branch-free selects)
    q = int(k) & 3
    odd = (q & 1) != 0
    s_val = cr if odd else sr
    c_val = sr if odd else cr
    return s_val * (1 - 2 * ((q >> 1) & 1)), c_val * (1 - 2 * (((q + 1) >> 1) & 1))


@_jit(inline="always")
def _propose(vx, vy, omega, theta, n, sd, mean_abs_y, frozen, rng):
    """One free flight, to the next collision: exact thinning (``frozen`` None, resolved
    at compile time) or the frozen-rate approximation.

    Returns (flight time, theta at the collision, lam, y, upx, upy, g, candidates); the
    flight time is NaN when the flight cannot be drawn (non-finite state or envelope, or
    more than MAX_CANDIDATES candidates), with candidates < 0 for the latter.
    """
    if frozen is None:
        return _propose_exact(vx, vy, omega, theta, n, sd, mean_abs_y, rng)
    return _propose_frozen(vx, vy, omega, theta, n, sd, mean_abs_y, rng)


@_jit(inline="always")
def _propose_exact(vx, vy, omega, theta, n, sd, mean_abs_y, rng):
    """Thinning: candidates from the envelope intensity (constant during the flight, since
    |v| and |omega| are), each accepted with probability |g(t)| / (B(lambda) + |Y|)."""
    speed = math.sqrt(vx * vx + vy * vy)
    aw = abs(omega)
    inv_rate = 1.0 / (n * (L * speed + 0.25 * L * L * aw + L * mean_abs_y))
    if not (inv_rate < _INF and theta - theta == 0.0):  # NaN/inf state (NaN fails every compare)
        return math.nan, theta, 0.0, 0.0, 0.0, 0.0, 0.0, 0
    flight = 0.0
    cand = 0
    while True:
        cand += 1
        dt = exponential(rng) * inv_rate
        flight += dt
        theta = theta + omega * dt
        if not abs(theta) <= THETA_WRAP:  # rarely taken (tiny n, or a NaN/inf theta)
            theta = np.fmod(theta, _TWO_PI)
            if not theta - theta == 0.0:
                return math.nan, theta, 0.0, 0.0, 0.0, 0.0, 0.0, 0
        if cand > MAX_CANDIDATES:
            return math.nan, theta, 0.0, 0.0, 0.0, 0.0, 0.0, -cand
        lam, y, bound = _sample_contact(speed, aw, sd, mean_abs_y, rng)
        sn, cs = _sincos(theta)
        g = -vx * sn + vy * cs + lam * omega - y
        if uniform(rng) * bound < abs(g):
            return flight, theta, lam, y, -sn, cs, g, cand


@_jit(inline="always")
def _propose_frozen(vx, vy, omega, theta, n, sd, mean_abs_y, rng):
    """Frozen rate: waiting time from the flux at the start of the flight, then turn."""
    speed = math.sqrt(vx * vx + vy * vy)
    aw = abs(omega)
    sn, cs = _sincos(theta)
    w0 = -vx * sn + vy * cs
    rate = n * _mean_abs_gap_integral(w0, omega, sd)
    dt = exponential(rng) / rate
    if not (dt < _INF and speed + aw < _INF):  # NaN/inf state or rate
        return math.nan, theta, 0.0, 0.0, 0.0, 0.0, 0.0, 0
    theta = theta + omega * dt
    if abs(theta) > THETA_WRAP:
        theta = np.fmod(theta, _TWO_PI)
    sn, cs = _sincos(theta)
    cand = 0
    while True:
        cand += 1
        if cand > MAX_CANDIDATES:
            return math.nan, theta, 0.0, 0.0, 0.0, 0.0, 0.0, -cand
        lam, y, bound = _sample_contact(speed, aw, sd, mean_abs_y, rng)
        g = -vx * sn + vy * cs + lam * omega - y
        if uniform(rng) * bound < abs(g):
            return dt, theta, lam, y, -sn, cs, g, cand


@_jit(inline="always")
def _collide(vx, vy, omega, lam, upx, upy, g, alpha, m, inertia):
    """Apply the normal impulse J = -(1+alpha) g / (1/m + 1/M + lambda^2/I) (paper eq 7)."""
    j = -(1.0 + alpha) * g / (1.0 / m + 1.0 / M + lam * lam / inertia)
    return vx + j * upx / M, vy + j * upy / M, omega + lam * j / inertia


# --- bookkeeping on the uniform time grid -------------------------------------------

@_jit(inline="always")
def _block_push(blocks, series, x):
    """Feed one bin mean into the online Flyvbjerg-Petersen blocking accumulator: level k
    holds sums over means of 2^k consecutive bins (a pending half-block waits for its pair)."""
    for level in range(NLEVELS):
        blocks[series, level, B_SUM] += x
        blocks[series, level, B_SUMSQ] += x * x
        blocks[series, level, B_COUNT] += 1.0
        if blocks[series, level, B_HAS] == 0.0:
            blocks[series, level, B_PENDING] = x
            blocks[series, level, B_HAS] = 1.0
            return
        x = 0.5 * (blocks[series, level, B_PENDING] + x)
        blocks[series, level, B_HAS] = 0.0


@_jit()
def _sample_state(vx, vy, omega, theta, params, hist, hmom):
    """Histogram the normal and axial velocity and omega at one grid time."""
    c = math.cos(theta)
    s = math.sin(theta)
    xs = (-vx * s + vy * c, vx * c + vy * s, omega)
    nb = hist.shape[1]
    for q in range(3):
        x = xs[q]
        span = params[P_WMAX] if q == 2 else params[P_VMAX]
        k = int(math.floor((x + span) / (2.0 * span) * nb))
        if 0 <= k < nb:
            hist[q, k] += 1
        x2 = x * x
        hmom[q, H_X2] += x2
        hmom[q, H_X4] += x2 * x2


@_jit(inline="always")
def _add_flight(e_t, e_r, duration, theta0, vx, vy, omega, state, params, counts, blocks, hist, hmom):
    """Spread a flight of constant energies (e_t, e_r) over the uniform time grid."""
    h = params[P_H]
    sampling = params[P_HIST] != 0.0
    fill = state[S_BINFILL]
    bin_t = state[S_BINT]
    bin_r = state[S_BINR]
    elapsed = 0.0
    left = duration
    while left > 0.0:
        room = h - fill
        if left < room:
            fill += left
            bin_t += e_t * left
            bin_r += e_r * left
            break
        bin_t += e_t * room
        bin_r += e_r * room
        left -= room
        elapsed += room
        _block_push(blocks, 0, bin_t / h)
        _block_push(blocks, 1, bin_r / h)
        counts[C_BINS] += 1
        if sampling:  # the grid time closing this bin lies inside the flight
            _sample_state(vx, vy, omega, theta0 + omega * elapsed, params, hist, hmom)
            counts[C_SAMPLES] += 1
        fill = 0.0
        bin_t = 0.0
        bin_r = 0.0
    state[S_BINFILL] = fill
    state[S_BINT] = bin_t
    state[S_BINR] = bin_r


@_jit(inline="always")
def _constants(params):
    """The scene's constants as the kernels use them: n L^2, m/M, I/(M L^2), alpha, the
    bath's normal-velocity spread sd = sqrt(T/m), 1/T (energies are accumulated in units of
    T: no overflow of E^2 for any T) and E|Y| = sd sqrt(2/pi)."""
    m = params[P_M]
    sd = math.sqrt(params[P_T] / m)
    return params[P_N], m, params[P_I], params[P_ALPHA], sd, 1.0 / params[P_T], sd * _SQRT_2_OVER_PI


# --- kernels -------------------------------------------------------------------------

@_jit()
def run_chunk(state, rng, params, acc, counts, blocks, hist, hmom, max_collisions, max_time, frozen):
    """Run collisions until ``max_collisions`` more are accepted or the time reaches
    ``max_time``; no flight is left pending.

    A flight that would end after ``max_time`` is cut exactly at ``max_time``: its part up
    to ``max_time`` is accumulated, theta is turned to ``max_time`` and the collision is
    dropped. For the exact method this changes nothing in law (the candidate envelope is
    a Poisson process of constant rate during the flight and rejected candidates leave
    the state unchanged, so restarting the thinning at ``max_time`` is equivalent); so the
    burn-in ends, and the averaging window starts, exactly at ``max_time`` (no
    length-biased straddling flight). For the frozen-rate approximation the restarted
    flight redraws its frozen rate, one more flight of the same approximation.

    All arrays are updated in place, so a run may be split into chunks without changing
    a single number. On a non-finite state or a runaway flight, counts[C_ERROR] is set
    (ERR_NONFINITE, ERR_CANDIDATES) and the kernel returns at once, state unchanged.

    Parameters
    ----------
    state : numpy.ndarray
        The needle's state (``S_*``, float64, :data:`STATE_SIZE`), updated in place.
    rng : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    params : numpy.ndarray
        The parameters (``P_*``, :func:`needlebath.dsmc.replica.kernel_params`).
    acc : numpy.ndarray
        Time integrals of E_T/T, E_R/T, 1, (E_T/T)^2, (E_R/T)^2 (``A_*``).
    counts : numpy.ndarray
        Collisions, candidates, bins, samples and the error code (``C_*``, int64).
    blocks : numpy.ndarray
        The blocking accumulators of E_T and E_R, shape (NSERIES, NLEVELS, BLOCK_FIELDS).
    hist : numpy.ndarray
        Histograms of v_normal, v_axial and omega at the grid times, shape (3, nbins), int64
        (untouched unless ``P_HIST``).
    hmom : numpy.ndarray
        Their sums of x^2 and x^4, shape (3, 2).
    max_collisions : int
        Collisions to accept in this call.
    max_time : float
        The time at which the call stops at the latest, in absolute reduced time units
        (``math.inf``: none).
    frozen : int or None
        None for the exact thinning, 1 for the frozen rate (a compile-time switch).

    Returns
    -------
    int
        The collisions accepted in this call.
    """
    n, m, inertia, alpha, sd, inv_temp, mean_abs_y = _constants(params)
    vx = state[S_VX]
    vy = state[S_VY]
    omega = state[S_OMEGA]
    theta = state[S_THETA]
    time = state[S_TIME]
    h = params[P_H]
    # time integrals in locals (the arrays may alias; locals stay in registers), continued
    # from the arrays so that splitting a run into chunks does not change the summation
    s_et = acc[A_ET]
    s_er = acc[A_ER]
    s_et2 = acc[A_ET2]
    s_er2 = acc[A_ER2]
    s_time = acc[A_TIME]
    done = 0
    cand = 0
    while done < max_collisions and time < max_time:
        theta_start = theta
        flight, theta, lam, y, upx, upy, g, nc = _propose(vx, vy, omega, theta, n, sd,
                                                          mean_abs_y, frozen, rng)
        if not flight < _INF:  # NaN: the flight could not be drawn (one compare per flight)
            counts[C_ERROR] = ERR_CANDIDATES if nc < 0 else ERR_NONFINITE
            theta = theta_start
            break
        cand += nc
        cut = time + flight > max_time
        if cut:  # the flight straddles max_time: keep only its part before it
            flight = max_time - time
            theta = theta_start + omega * flight
            if abs(theta) > THETA_WRAP:
                theta = np.fmod(theta, _TWO_PI)
        # kept on purpose as a twin of dsmc.encounter.run_chunk's accumulation of a wait:
        # one shared inline helper returning the five sums slowed this loop by 25 %
        e_t = 0.5 * M * (vx * vx + vy * vy) * inv_temp
        e_r = 0.5 * inertia * omega * omega * inv_temp
        s_et += e_t * flight
        s_er += e_r * flight
        s_et2 += e_t * e_t * flight
        s_er2 += e_r * e_r * flight
        s_time += flight
        fill = state[S_BINFILL] + flight
        if fill < h:  # the flight ends inside the current bin (the usual case)
            state[S_BINFILL] = fill
            state[S_BINT] += e_t * flight
            state[S_BINR] += e_r * flight
        else:
            _add_flight(e_t, e_r, flight, state[S_THETA0], vx, vy, omega, state, params,
                        counts, blocks, hist, hmom)
        if cut:
            time = max_time
            state[S_THETA0] = theta
            break
        vx, vy, omega = _collide(vx, vy, omega, lam, upx, upy, g, alpha, m, inertia)
        time += flight
        state[S_THETA0] = theta
        done += 1
    acc[A_ET] = s_et
    acc[A_ER] = s_er
    acc[A_ET2] = s_et2
    acc[A_ER2] = s_er2
    acc[A_TIME] = s_time
    state[S_VX] = vx
    state[S_VY] = vy
    state[S_OMEGA] = omega
    state[S_THETA] = theta
    state[S_TIME] = time
    counts[C_COLL] += done
    counts[C_CAND] += cand
    return done


@_jit()
def relax_replica(state, rng, params, times, sum_t, sum_t2, sum_r, sum_r2, frozen):
    """Add E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 of one replica at the sorted ``times``
    (absolute time units) to the ensemble sums (in units of T, so that nothing overflows
    for any T).

    The state at time t is the one after all collisions before t.

    Parameters
    ----------
    state : numpy.ndarray
        The needle's state (``S_*``, float64, :data:`STATE_SIZE`), updated in place.
    rng : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    params : numpy.ndarray
        The parameters (``P_*``, :func:`needlebath.dsmc.replica.kernel_params`).
    times : numpy.ndarray
        Sorted times, in absolute reduced time units.
    sum_t, sum_t2, sum_r, sum_r2 : numpy.ndarray
        The ensemble sums of E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 at ``times``, added to in place.
    frozen : int or None
        None for the exact thinning, 1 for the frozen rate (a compile-time switch).

    Returns
    -------
    tuple of (int, int)
        (collisions, candidates); collisions = -1 when a flight could not be drawn
        (non-finite state or runaway thinning), the sums then incomplete.
    """
    n, m, inertia, alpha, sd, inv_temp, mean_abs_y = _constants(params)
    vx = state[S_VX]
    vy = state[S_VY]
    omega = state[S_OMEGA]
    theta = state[S_THETA]
    t = 0.0
    j = 0
    nt = times.shape[0]
    ncoll = 0
    cand = 0
    while j < nt:
        flight, theta, lam, y, upx, upy, g, nc = _propose(vx, vy, omega, theta, n, sd,
                                                          mean_abs_y, frozen, rng)
        if not flight < _INF:
            return -1, cand
        cand += nc
        t += flight
        x_t = 0.5 * M * (vx * vx + vy * vy) * inv_temp
        x_r = 0.5 * inertia * omega * omega * inv_temp
        while j < nt and times[j] < t:  # state unchanged during the flight
            sum_t[j] += x_t
            sum_t2[j] += x_t * x_t
            sum_r[j] += x_r
            sum_r2[j] += x_r * x_r
            j += 1
        vx, vy, omega = _collide(vx, vy, omega, lam, upx, upy, g, alpha, m, inertia)
        ncoll += 1
    state[S_VX] = vx
    state[S_VY] = vy
    state[S_OMEGA] = omega
    state[S_THETA] = theta
    return ncoll, cand


def new_arrays(nbins: int):
    """Fresh accumulators (acc, counts, blocks, hist, hmom) for one replica.

    Parameters
    ----------
    nbins : int
        Histogram bins; 1 when no histograms are sampled (the kernel then never touches
        ``hist``).

    Returns
    -------
    tuple of numpy.ndarray
        Zeroed ``acc`` (ACC_SIZE,), ``counts`` (COUNT_SIZE,) int64, ``blocks`` (NSERIES,
        NLEVELS, BLOCK_FIELDS), ``hist`` (3, nbins) int64 and ``hmom`` (3, 2).
    """
    return (np.zeros(ACC_SIZE), np.zeros(COUNT_SIZE, dtype=np.int64),
            np.zeros((NSERIES, NLEVELS, BLOCK_FIELDS)), np.zeros((3, nbins), dtype=np.int64),
            np.zeros((3, 2)))
