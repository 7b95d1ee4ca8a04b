"""Plain-Python reference of the DSMC kernels (slow; for tests only).

Written out directly from the algorithm (see :mod:`dsmc.kernel`) with math.sin/math.cos and
the plain-Python twin of the generator, drawing random numbers in the same order as the
kernel, so that both follow the same trajectory (to rounding) for as long as no acceptance
test falls within rounding of its threshold.
"""

from __future__ import annotations

import math

from needlebath.dsmc.rng import PyXoshiro

__all__ = ["simulate", "flux_integral"]


def flux_integral(w0, omega, sd, length=1.0):
    """int over the needle of E|w0 + lambda omega - Y|, Y ~ N(0, sd^2), by adaptive quadrature
    of h(w) = w erf(w/(sd sqrt 2)) + 2 sd phi(w/sd)."""
    from scipy.integrate import quad

    def h(lam):
        w = w0 + lam * omega
        z = w / sd
        return w * math.erf(z / math.sqrt(2.0)) + 2.0 * sd * math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)

    return quad(h, -0.5 * length, 0.5 * length, epsabs=0.0, epsrel=1e-13, limit=200)[0]


def _contact(rng, speed, aw, sd):
    """(lambda, Y, bound) from the density ~ (|v| + |lambda||omega| + |Y|) phi(Y)."""
    mean_abs_y = sd * math.sqrt(2.0 / math.pi)
    weights = (speed, 0.25 * aw, mean_abs_y)  # L = 1
    u = rng.uniform() * sum(weights)
    if u < weights[0]:
        lam = rng.uniform() - 0.5
        y = sd * rng.normal()
    elif u < weights[0] + weights[1]:
        lam = 0.5 * math.sqrt(rng.uniform())
        if rng.uniform() < 0.5:
            lam = -lam
        y = sd * rng.normal()
    else:
        lam = rng.uniform() - 0.5
        y = sd * math.sqrt(-2.0 * math.log(rng.uniform_open()))
        if rng.uniform() < 0.5:
            y = -y
    return lam, y, speed + abs(lam) * aw + abs(y)


def simulate(scene, collisions, rng_state, vx, vy, omega, theta, *, rate="exact",
             bin_width=None, trajectory=False):
    """Run ``collisions`` collisions of one needle from the given state.

    Parameters
    ----------
    scene : Scene
    collisions : int
    rng_state : array of 4 uint64
        Generator state (not modified).
    vx, vy, omega, theta : float
        Initial state (M = L = 1).
    rate : {"exact", "frozen"}
    bin_width : float or None
        If given, also return the bin means of E_T and E_R on the uniform grid of this
        width (complete bins only).
    trajectory : bool
        Also return the state (vx, vy, omega, theta) after each collision and the
        collision times (``trajectory``, ``collision_times``).

    Returns
    -------
    dict with ``sum_et``, ``sum_er``, ``sum_et2``, ``sum_er2`` (time integrals), ``time``,
    ``candidates``, and optionally ``bins_t``, ``bins_r``, ``trajectory``.
    """
    rng = PyXoshiro(rng_state)
    n, m, inertia, alpha, temp = scene.density, scene.mass_ratio, scene.inertia, scene.alpha, scene.temperature
    sd = math.sqrt(temp / m)
    out = {"sum_et": 0.0, "sum_er": 0.0, "sum_et2": 0.0, "sum_er2": 0.0, "time": 0.0, "candidates": 0}
    traj, times, bins_t, bins_r = [], [], [], []
    t_now = 0.0
    for _ in range(collisions):
        speed = math.hypot(vx, vy)
        aw = abs(omega)
        if rate == "exact":
            bound_rate = n * (speed + 0.25 * aw + sd * math.sqrt(2.0 / math.pi))
            flight = 0.0
            while True:
                out["candidates"] += 1
                dt = rng.exponential() / bound_rate
                flight += dt
                theta += omega * dt
                lam, y, bound = _contact(rng, speed, aw, sd)
                g = -vx * math.sin(theta) + vy * math.cos(theta) + lam * omega - y
                if rng.uniform() * bound < abs(g):
                    break
        else:
            w0 = -vx * math.sin(theta) + vy * math.cos(theta)
            flight = rng.exponential() / (n * flux_integral(w0, omega, sd))
            theta += omega * flight
            while True:
                out["candidates"] += 1
                lam, y, bound = _contact(rng, speed, aw, sd)
                g = -vx * math.sin(theta) + vy * math.cos(theta) + lam * omega - y
                if rng.uniform() * bound < abs(g):
                    break
        e_t = 0.5 * (vx * vx + vy * vy)
        e_r = 0.5 * inertia * omega * omega
        out["sum_et"] += e_t * flight
        out["sum_er"] += e_r * flight
        out["sum_et2"] += e_t * e_t * flight
        out["sum_er2"] += e_r * e_r * flight
        if bin_width is not None:
            # bins [k h, (k+1) h) overlapped by the flight [t_now, t_now + flight)
            t_end = t_now + flight
            k = int(t_now // bin_width)
            while (k + 1) * bin_width <= t_end:
                lo = max(t_now, k * bin_width)
                _bin_add(bins_t, bins_r, k, e_t * ((k + 1) * bin_width - lo) / bin_width,
                         e_r * ((k + 1) * bin_width - lo) / bin_width)
                k += 1
            lo = max(t_now, k * bin_width)
            _bin_add(bins_t, bins_r, k, e_t * (t_end - lo) / bin_width, e_r * (t_end - lo) / bin_width)
            t_now = t_end
        # the collision, paper eq (7): normal impulse J on the needle at lambda
        upx, upy = -math.sin(theta), math.cos(theta)
        j = -(1.0 + alpha) * g / (1.0 / m + 1.0 + lam * lam / inertia)
        vx += j * upx
        vy += j * upy
        omega += lam * j / inertia
        out["time"] += flight
        if trajectory:
            traj.append((vx, vy, omega, theta))
            times.append(out["time"])
    if bin_width is not None:
        complete = int(out["time"] // bin_width)
        out["bins_t"] = bins_t[:complete]
        out["bins_r"] = bins_r[:complete]
    if trajectory:
        out["trajectory"] = traj
        out["collision_times"] = times
    return out


def _bin_add(bins_t, bins_r, k, x_t, x_r):
    while len(bins_t) <= k:
        bins_t.append(0.0)
        bins_r.append(0.0)
    bins_t[k] += x_t
    bins_r[k] += x_r
