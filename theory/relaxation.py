"""Relaxation of gamma_T(t), gamma_R(t) towards the stationary state in the Gaussian ansatz.

Energy balance of the homogeneous Boltzmann equation for the needle (the moment equations
whose stationary point is eqs 14-15 of Viot & Talbot, PRE 69, 2004). With the Gaussian
ansatz v_n ~ N(0, gamma_T T/M), omega ~ N(0, gamma_R T/I), the point's normal velocity
Y ~ N(0, T/m), the contact's relative normal velocity at lambda = x L/2 is
g = v_n - Y + lambda omega ~ N(0, s^2), s^2 = s0^2 (1 + a k x^2),
s0^2 = T (M + m gamma_T)/(m M), and collisions occur at rate n |g| d lambda. With
J = -(1 + alpha) g / D, D = D0 (1 + k x^2), D0 = 1/m + 1/M, the energy changes are
Delta E_T = J v_n + J^2/(2M) and Delta E_R = lambda J omega + lambda^2 J^2/(2I). For
jointly Gaussian (X, g), E[|g| g X] = Cov(X, g) E|g|^3 / s^2 with E|g|^3 =
2 sqrt(2/pi) s^3, Cov(v_n, g) = gamma_T T/M, Cov(omega, g) = lambda gamma_R T/I, so

    d(gamma_T T)/dt   = n L 2 sqrt(2/pi) (1+alpha)/(M D0) s0
                        [ (1+alpha) s0^2/(2 D0) I2 - gamma_T T I1 ]
    d(gamma_R T/2)/dt = n L (L^2/4) 2 sqrt(2/pi) (1+alpha)/(I D0) s0
                        [ (1+alpha) s0^2/(2 D0) I4 - gamma_R T I3 ]

(<E_T> = gamma_T T for two translational degrees of freedom, <E_R> = gamma_R T/2;
lambda^2 = L^2 x^2/4; both faces give the even integrand, int_{-L/2}^{L/2} d lambda =
L int_0^1 dx.) Since s0^2/D0 = T (M + m gamma_T)/(M + m), the brackets vanish exactly
when (1+alpha)/2 I2 = b I1 (eq 14) and (1+alpha)/2 I4 = a I3 (eq 15).

Times are in units of L sqrt(M/T), the bath density n = scene.density.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from needlebath.theory.gaussian import check_k, k_of, solve
from needlebath.theory.integrals import integrals
from needlebath.limits import check_start, check_times
from needlebath.result import Cost, Provenance, Relaxation
from needlebath.scene import L, M, InputError, Scene

__all__ = ["relax", "rates", "energy_balance", "relaxation_times", "jacobian"]

#: Latest output time accepted, in slowest decay times (the state is stationary long before).
MAX_RELAXATION_TIMES = 1e6
#: Tolerances of the ODE integration (gamma is O(1), so atol is a relative 1e-13 too).
RTOL = 1e-11
ATOL = 1e-13


def energy_balance(scene: Scene, gamma_T, gamma_R):
    """Gain and loss terms of the two energy balances (module docstring), vectorised; valid for
    any k (no range check).

    With them d gamma_T/dt = gain_T - loss_T gamma_T and d gamma_R/dt = gain_R - loss_R
    gamma_R, the Gaussian-ansatz energy balance whose stationary state is eqs (14)-(15). The
    loss rates are the rates at which the needle's energies relax at fixed gains; they are
    not decay times (see :func:`relaxation_times`).

    Parameters
    ----------
    scene : Scene
        Restitution alpha, mass ratio m/M, inertia I/(M L^2), density n L^2 (the rates are
        proportional to n) and temperature T.
    gamma_T, gamma_R : array_like
        The needle's temperature ratios (gamma_T > 0, gamma_R >= 0).

    Returns
    -------
    gain_T, loss_T, gain_R, loss_R : numpy.ndarray
        Per unit time L sqrt(M/T): the gains in temperature ratio per unit time, the losses
        in inverse time.
    """
    gamma_T = np.asarray(gamma_T, dtype=float)
    gamma_R = np.asarray(gamma_R, dtype=float)
    alpha, m, inertia = scene.restitution, scene.mass_ratio, scene.inertia
    n, T = scene.density, scene.temperature
    D0 = 1.0 / m + 1.0 / M
    k = k_of(m, inertia)
    mt = M + m * gamma_T
    a = gamma_R * (M + m) / mt  # eq (16)
    s0 = np.sqrt(T * mt / (m * M))
    ints = integrals(a, k)
    tau = L * math.sqrt(M / T)  # physical time per reduced time unit
    pref = tau * n * L * 2.0 * math.sqrt(2.0 / math.pi) * (1.0 + alpha) / D0 * s0
    gain = 0.5 * (1.0 + alpha) * mt / (M + m)  # (1+alpha) s0^2/(2 D0) / T
    # d(gamma_T T)/dt = pref/M [gain T I2 - gamma_T T I1]: divide by T
    c_T = pref / M
    # d(gamma_R T/2)/dt = pref (L^2/4)/I [gain T I4 - gamma_R T I3]: multiply by 2/T
    c_R = 2.0 * pref * (L * L / 4.0) / inertia
    return c_T * gain * ints.I2, c_T * ints.I1, c_R * gain * ints.I4, c_R * ints.I3


def rates(scene: Scene, gamma_T, gamma_R):
    """d gamma_T/dt and d gamma_R/dt of the Gaussian energy balance (module docstring).

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio, inertia, density n and temperature T.
    gamma_T, gamma_R : array_like
        Current temperature ratios (gamma_T > 0, gamma_R >= 0).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Time derivatives, time in units of L sqrt(M/T).
    """
    gain_T, loss_T, gain_R, loss_R = energy_balance(scene, gamma_T, gamma_R)
    return gain_T - loss_T * gamma_T, gain_R - loss_R * gamma_R


def jacobian(scene: Scene, gamma_T: float, gamma_R: float) -> np.ndarray:
    """Jacobian d(rates)/d(gamma_T, gamma_R) of the energy balance at one state.

    Central differences with a relative step 1e-6 (the rates are smooth; the result is
    accurate to ~1e-10 relative).

    Parameters
    ----------
    scene : Scene
        The scene (the rates are proportional to its density n L^2).
    gamma_T, gamma_R : float
        The state, temperature ratios (gamma_T > 0, gamma_R >= 0).

    Returns
    -------
    numpy.ndarray
        Shape (2, 2): row i the derivative of d gamma_i/dt (i = T, R) by gamma_T (column 0)
        and gamma_R (column 1), in inverse units of time L sqrt(M/T).
    """
    g = np.array([float(gamma_T), float(gamma_R)])
    jac = np.empty((2, 2))
    for j in range(2):
        h = 1e-6 * max(g[j], 1e-3)
        e = np.zeros(2)
        e[j] = h
        plus = np.array(rates(scene, *(g + e)), dtype=float)
        minus = np.array(rates(scene, *np.maximum(g - e, 0.0)), dtype=float)
        jac[:, j] = (plus - minus) / (h + min(h, g[j]))
    return jac


def relaxation_times(scene: Scene, gamma_T=None, gamma_R=None):
    """Decay times (tau_slow, tau_fast) of the linearised energy balance, tau_slow >= tau_fast.

    tau = 1/abs(Re lambda) for the two eigenvalues lambda of the Jacobian of :func:`rates` at
    (gamma_T, gamma_R) (default: the stationary state of :func:`theory.solve`, where they
    are the exact asymptotic decay times of the Gaussian theory).

    The loss rates of the two balances (1/tau = loss in d gamma/dt = gain - loss gamma)
    are not decay times: the gains depend on both gammas, and for light needles
    (m/M = 100, alpha = 0.9) the slowest mode decays 15 times more slowly than the loss
    rate of gamma_T at the stationary state suggests (tau_slow = 20.6 vs 1/loss_T = 1.37).

    Parameters
    ----------
    scene : Scene
        The scene; the times scale as 1/n with its density n L^2.
    gamma_T, gamma_R : float, optional
        The state to linearise about, temperature ratios; default the stationary state.

    Returns
    -------
    tau_slow, tau_fast : float
        Decay times in units of L sqrt(M/T) (inf where an eigenvalue is zero).
    """
    if gamma_T is None or gamma_R is None:
        st = solve(scene)
        gamma_T = st.gamma_T if gamma_T is None else gamma_T
        gamma_R = st.gamma_R if gamma_R is None else gamma_R
    # the rates are proportional to n: differentiate at n L^2 = 1 (no overflow for any n)
    unit = Scene(scene.restitution, scene.mass_ratio, scene.inertia, density=1.0,
                 temperature=scene.temperature)
    ev = np.linalg.eigvals(jacobian(unit, gamma_T, gamma_R))
    rate = np.sort(np.abs(ev.real))
    with np.errstate(divide="ignore"):
        return float(1.0 / rate[0] / scene.density), float(1.0 / rate[1] / scene.density)


def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times) -> Relaxation:
    """Integrate the Gaussian energy balance from (gamma_T0, gamma_R0) at t = 0.

    Parameters
    ----------
    scene : Scene
        The scene; the density n sets the time scale (rates are proportional to n).
    gamma_T0 : float
        Initial translational temperature ratio, > 0.
    gamma_R0 : float
        Initial rotational temperature ratio, >= 0.
    times : array_like
        Output times, 1-D, finite, >= 0, non-decreasing, in units of L sqrt(M/T).

    Returns
    -------
    Relaxation
        gamma_T(t), gamma_R(t) at ``times`` (error arrays None: deterministic), the scene,
        the cost (seconds) and the provenance (the start and the ODE tolerances).

    Notes
    -----
    Integrated with ``scipy.integrate.solve_ivp`` (LSODA: it switches to BDF when the
    system is stiff, i.e. when the two modes relax on very different time scales, as
    for small mass ratios or inertias), rtol = RTOL, atol = ATOL. At long times the solution tends to :func:`theory.solve`.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"relax needs a Scene, got {type(scene).__name__}")
    t0, c0 = time.perf_counter(), time.process_time()
    g_T0, g_R0 = check_start(gamma_T0, gamma_R0)
    t = check_times(times)
    check_k(scene.mass_ratio, scene.inertia)
    if t[-1] > 0.0:
        # far beyond the relaxation the solution is the stationary state; LSODA asked for
        # 1e300 time units takes steps that overflow the rates
        t_limit = MAX_RELAXATION_TIMES * relaxation_times(scene)[0]
        if not t[-1] <= t_limit:
            raise InputError(f"times must be <= {MAX_RELAXATION_TIMES:.0e} slowest relaxation times "
                             f"({t_limit:.3g} L sqrt(M/T)), got {t[-1]:.3g}")

    def rhs(_t, y):
        # trial stages may overshoot below 0 by rounding; the physical domain is >= 0
        dT, dR = rates(scene, max(y[0], 0.0), max(y[1], 0.0))
        return [float(dT), float(dR)]

    out_T = np.empty(t.size)
    out_R = np.empty(t.size)
    at0 = t == 0.0
    out_T[at0], out_R[at0] = g_T0, g_R0
    later = ~at0
    if later.any():
        # solve_ivp wants strictly increasing t_eval; repeated times are filled after
        tu, inverse = np.unique(t[later], return_inverse=True)
        sol = solve_ivp(rhs, (0.0, float(tu[-1])), [g_T0, g_R0], method="LSODA",
                        t_eval=tu, rtol=RTOL, atol=ATOL)
        if not sol.success:  # pragma: no cover - LSODA on this smooth system
            raise RuntimeError(f"relaxation ODE failed: {sol.message}")
        out_T[later] = sol.y[0][inverse]
        out_R[later] = sol.y[1][inverse]
    cost = Cost(wall_seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0)
    return Relaxation(times=t.copy(), gamma_T=out_T, gamma_R=out_R, scene=scene, cost=cost,
                      provenance=Provenance.of("theory", None, gamma_T0=g_T0, gamma_R0=g_R0, ode="LSODA",
                                               rtol=RTOL, atol=ATOL))
