"""Stationary temperatures of the needle from the Gaussian-ansatz energy balance
(Viot & Talbot, PRE 69, 2004, eqs 14-17).

Eq (15), a I3(a, k) = (1 + alpha)/2 I4(a, k), is one equation for a at fixed (alpha, k).
Its root is always bracketed by [0, 1]: with g(a) = a I3 - (1 + alpha)/2 I4,

* g(0) = -(1 + alpha)/2 I4(0, k) < 0, since I4 > 0;
* g(1) = (1 - alpha)/2 I3(1, k) >= 0, since at a = 1 the integrands of I3 and I4 are
  both x^2 / sqrt(1 + k x^2) (so I3 = I4), with equality only for alpha = 1, where the
  root is a = 1 (and then b = 1: I1 = I2 at a = 1), i.e. equipartition.

The root is unique: h(a) = a I3/I4 rises strictly from 0 to 1 on [0, 1] (checked
numerically for k in [1e-10, 1e7] in ``tests/test_theory_solve.py``), and eq (15) reads
h(a) = (1 + alpha)/2 in [1/2, 1]; this h is the function Brent's method works on.

Then b = (1 + alpha)/2 I2/I1 (eq 14), and inverting eqs (16)-(17),
gamma_T = b M / (M + m (1 - b)), gamma_R = a (M + m gamma_T) / (M + m).

One scene is solved by the compiled scalar kernels of :mod:`needlebath.theory._kernels`
(the integrals at one (a, k), Brent's root of h, then b and the gammas), a grid by the
same kernels in a loop; :func:`_solve_reference`, the integral arrays of
:mod:`needlebath.theory.integrals` with ``scipy.optimize.brentq``, is the plain route the
tests hold them against.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from needlebath.theory import _kernels
from needlebath.theory.integrals import integrals
from needlebath.result import Cost, Provenance, SteadyResult
from needlebath.scene import L, M, InputError, Scene, check_number, k_of

__all__ = ["TheoryResult", "solve", "solve_grid", "k_of", "gammas_from_ab",
           "collision_frequency", "collision_rate", "check_k", "K_MAX"]

#: Largest k for which the integrals and the uniqueness of the root of eq (15) are tested
#: (tests/test_theory_integrals.py, tests/test_theory_solve.py). k -> 0 is the disk limit
#: and works down to k = 0.
K_MAX = 1e7


def check_k(mass_ratio, inertia):
    """k of the scene(s), refused where it leaves the range the theory is validated on.

    Parameters
    ----------
    mass_ratio, inertia : array_like
        m/M > 0 and I/(M L^2) > 0, as for :func:`needlebath.scene.k_of`.

    Returns
    -------
    numpy.ndarray or float
        The paper's k (dimensionless), broadcast over the inputs.

    Raises
    ------
    InputError
        When any k exceeds :data:`K_MAX`.
    """
    k = k_of(mass_ratio, inertia)
    big = np.asarray(k > K_MAX)
    if np.any(big):
        i = np.flatnonzero(big.ravel())[0]
        kb = float(np.ravel(k)[i])
        mb = float(np.ravel(np.broadcast_to(mass_ratio, np.shape(k)))[i])
        ib = float(np.ravel(np.broadcast_to(inertia, np.shape(k)))[i])
        raise InputError(f"k = L^2/(4 I (1/m + 1/M)) = {kb:.3g} (I/(ML^2) = {ib:.3g}, m/M = {mb:.3g}) "
                         f"is outside the validated range [0, {K_MAX:g}] of the theory")
    return k


def gammas_from_ab(a, b, mass_ratio):
    """gamma_T, gamma_R from a and b by inverting eqs (16)-(17), vectorised.

    Eq (17), b = gamma_T (M + m)/(M + m gamma_T), gives gamma_T = b M/(M + m (1 - b));
    eq (16) then gives gamma_R = a (M + m gamma_T)/(M + m).

    Parameters
    ----------
    a : array_like
        The paper's a = gamma_R (M + m)/(M + m gamma_T) (eq 16), dimensionless.
    b : array_like
        The paper's b = gamma_T (M + m)/(M + m gamma_T) (eq 17), dimensionless.
    mass_ratio : array_like
        m/M > 0.

    Returns
    -------
    gamma_T, gamma_R : numpy.ndarray
        The translational and rotational temperature ratios, broadcast over the inputs.
    """
    m = np.asarray(mass_ratio, dtype=float)
    gamma_T = b * M / (M + m * (1.0 - b))
    gamma_R = a * (M + m * gamma_T) / (M + m)
    return gamma_T, gamma_R


def _eq15(a, beta, k):
    """g(a) = a I3(a, k) - beta I4(a, k) (eq 15), scaled by 1/I4(a, k) to be O(1)."""
    ints = integrals(a, k)
    return a * ints.I3 / ints.I4 - beta


@dataclasses.dataclass(frozen=True)
class TheoryResult(SteadyResult):
    """Stationary temperature ratios of the Gaussian theory for one scene.

    Exact (to ~1e-13 relative) solution of eqs (14)-(17); the error bars are 0.
    """

    scene: Scene
    """The scene solved."""
    gamma_T: float
    """Translational temperature ratio <M v^2>/(2T)."""
    gamma_R: float
    """Rotational temperature ratio <I omega^2>/T."""
    a: float
    """The paper's a = gamma_R (M + m)/(M + m gamma_T) (eq 16), root of eq (15)."""
    b: float
    """The paper's b = gamma_T (M + m)/(M + m gamma_T) (eq 17), from eq (14)."""
    k: float
    """The paper's k = L^2/(4 I (1/m + 1/M))."""
    cost: Cost = Cost()
    """Wall time of the solve (no collisions: the theory is deterministic)."""
    provenance: Provenance = Provenance.of("theory", None)
    """Method "theory", seed None, version."""
    collision_frequency: float | None = None
    """Mean needle-point collision rate nu at the scene's density and the stationary
    temperatures, per unit time L sqrt(M/T) (:func:`collision_frequency`); computed
    at construction when not given."""

    def __post_init__(self):
        if self.collision_frequency is None:  # frozen: set once, through object.__setattr__
            object.__setattr__(self, "collision_frequency",
                               collision_frequency(self.scene, self.gamma_T, self.gamma_R))


def solve(scene: Scene) -> TheoryResult:
    """Solve eqs (14)-(17) for one scene (compiled scalar Brent root of eq 15 on [0, 1]).

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio and inertia are used; density and temperature do not
        enter the stationary ratios (they only set time and velocity scales).

    Returns
    -------
    TheoryResult
        gamma_T, gamma_R, a, b, k; relative accuracy ~1e-13 (tested to 1e-12 against the
        quadrature + brentq route and to 1e-10 against an independent adaptive-quadrature
        solution of eqs 14-15).
    """
    if not isinstance(scene, Scene):
        raise InputError(f"solve needs a Scene, got {type(scene).__name__}")
    t0, c0 = time.perf_counter(), time.process_time()
    m = scene.mass_ratio
    k = L * L * m * M / (4.0 * scene.inertia * (m + M))  # k_of, on floats
    if not k <= K_MAX:
        check_k(m, scene.inertia)
    a, b, gamma_T, gamma_R, J1, ok = _kernels.solve_scene(scene.restitution, m, k)
    if not ok:  # pragma: no cover - Brent's bisection safeguard converges on the bracket [0, 1]
        raise RuntimeError("eq (15) root finder did not converge")
    nu = float(_nu(scene.density, scene.temperature, m, k, a, gamma_T, J1))
    cost = Cost(wall_seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0)
    return TheoryResult(scene, gamma_T, gamma_R, a, b, k, cost, _PROVENANCE, nu)


#: Provenance of every :func:`solve` and :func:`solve_grid` result.
_PROVENANCE = Provenance.of("theory", None, root_finder="brent")


def _solve_reference(alpha, mass_ratio, inertia):
    """(a, b, gamma_T, gamma_R, k) of one scene by the plain route: the integral arrays of
    :func:`needlebath.theory.integrals.integrals` and ``scipy.optimize.brentq``."""
    from scipy.optimize import brentq

    beta = 0.5 * (1.0 + alpha)
    k = float(check_k(mass_ratio, inertia))
    if alpha == 1.0:
        a = 1.0  # g(1) = 0 exactly: equipartition
    else:
        a = brentq(lambda x: float(_eq15(x, beta, k)), 0.0, 1.0,
                   xtol=_kernels.XTOL, rtol=_kernels.RTOL, maxiter=_kernels.MAXITER)
    ints = integrals(a, k)
    b = 1.0 if alpha == 1.0 else beta * float(ints.I2 / ints.I1)
    gamma_T, gamma_R = gammas_from_ab(a, b, mass_ratio)
    return float(a), float(b), float(gamma_T), float(gamma_R), k


def _check_array(name, x, low, high=None, low_open=True):
    x = np.asarray(x, dtype=float) if not isinstance(x, np.ndarray) else x.astype(float)
    if x.size == 0:
        raise InputError(f"{name} is empty")
    bad = ~np.isfinite(x) | ((x <= low) if low_open else (x < low))
    if high is not None:
        bad |= x > high
    if np.any(bad):
        first = x[bad].ravel()[0]
        check_number(name, first, low=low, high=high, low_open=low_open, high_open=False)
    return x


#: Up to this many scenes :func:`solve_grid` calls :func:`solve`'s scalar kernel per scene.
_FEW_SCENES = 8


def solve_grid(restitution, mass_ratio=1.0, inertia=1.0 / 12.0, density=None, temperature=1.0) -> dict:
    """Solve eqs (14)-(17) on a broadcast grid of scenes, vectorised.

    Parameters
    ----------
    restitution : array_like
        alpha in [0, 1].
    mass_ratio : array_like
        m/M > 0.
    inertia : array_like
        I/(M L^2) > 0.
    density : array_like, optional
        Bath density n L^2 > 0; when given, ``collision_frequency`` (nu, per unit time
        L sqrt(M/T)) is returned too. It does not change the temperatures.
    temperature : float
        Bath temperature T (only enters nu).

    Returns
    -------
    dict of numpy.ndarray
        ``gamma_T``, ``gamma_R``, ``a``, ``b``, ``k``, each of the broadcast shape of the
        inputs, plus the broadcast inputs ``restitution``, ``mass_ratio``, ``inertia``
        (and ``density``, ``collision_frequency`` when a density is given).

    Notes
    -----
    Same equations and the same compiled kernels as :func:`solve`, looped over the
    scenes, so each point equals ``solve`` at that scene.
    """
    alpha = _check_array("restitution alpha", restitution, 0.0, 1.0, low_open=False)
    m = _check_array("mass ratio m/M", mass_ratio, 0.0)
    inertia = _check_array("inertia I/(M L^2)", inertia, 0.0)
    n = np.ones(()) if density is None else _check_array("density n L^2", density, 0.0)
    T = check_number("temperature T", temperature, low=0.0)
    alpha, m, inertia, n = np.broadcast_arrays(alpha, m, inertia, n)
    shape = alpha.shape
    if alpha.size > 10**8:
        raise InputError(f"grid of {alpha.size} scenes is too large (max 1e8)")
    alpha, m, inertia, n = (np.ascontiguousarray(v).ravel() for v in (alpha, m, inertia, n))
    k = np.ascontiguousarray(check_k(m, inertia), dtype=float)
    res = np.empty((5, alpha.size))
    if alpha.size <= _FEW_SCENES:
        # a few scenes go through solve's own kernel, one by one: a process that asks for one
        # scene (predict, theory) then loads one compiled kernel from numba's cache, not two
        for j in range(alpha.size):
            *res[:, j], ok = _kernels.solve_scene(float(alpha[j]), float(m[j]), float(k[j]))
            if not ok:  # pragma: no cover - see solve
                raise RuntimeError("eq (15) root finder did not converge")
    elif _kernels.solve_scenes(alpha, m, k, res):  # pragma: no cover - see solve
        raise RuntimeError("eq (15) root finder did not converge")
    a, b, gamma_T, gamma_R, J1 = res
    out = dict(gamma_T=gamma_T, gamma_R=gamma_R, a=a, b=b, k=k, restitution=alpha,
               mass_ratio=m, inertia=inertia)
    if density is not None:
        out["density"] = n
        out["collision_frequency"] = _nu(n, T, m, k, a, gamma_T, J1)
    return {key: v.reshape(shape) for key, v in out.items()}


def collision_frequency(scene: Scene, gamma_T: float, gamma_R: float) -> float:
    """Mean needle-point collision rate nu = n L sqrt(2/pi) s0 J1 (both faces).

    With the Gaussian ansatz the relative normal velocity of the contact point at
    x = 2 lambda / L is g ~ N(0, s0^2 (1 + a k x^2)), s0^2 = T (M + m gamma_T)/(m M),
    and the rate per unit length is n E|g| = n sqrt(2/pi) s; integrating over the
    needle gives nu.

    Parameters
    ----------
    scene : Scene
        Density n, temperature T, mass ratio and inertia are used.
    gamma_T, gamma_R : float
        Needle temperature ratios (> 0 and >= 0; e.g. the stationary ones of
        :func:`solve`).

    Returns
    -------
    float
        nu in collisions per unit time, time in units of L sqrt(M/T).
    """
    if not isinstance(scene, Scene):
        raise InputError(f"collision_frequency needs a Scene, got {type(scene).__name__}")
    gamma_T = check_number("gamma_T", gamma_T, low=0.0)
    gamma_R = check_number("gamma_R", gamma_R, low=0.0, low_open=False)
    check_k(scene.mass_ratio, scene.inertia)
    return float(collision_rate(scene, gamma_T, gamma_R))


def collision_rate(scene: Scene, gamma_T, gamma_R):
    """:func:`collision_frequency` vectorised over the gammas, with no range check on k.

    Parameters
    ----------
    scene : Scene
        Mass ratio m/M, inertia I/(M L^2), density n L^2 and temperature T of the bath.
    gamma_T, gamma_R : array_like
        The needle's temperature ratios (gamma_T > 0, gamma_R >= 0).

    Returns
    -------
    numpy.ndarray
        nu = n L sqrt(2/pi) s0 J1 (the Gaussian collision frequency, eq 18's rate) in
        collisions per unit time L sqrt(M/T).
    """
    m, T = scene.mass_ratio, scene.temperature
    a = gamma_R * (M + m) / (M + m * gamma_T)
    k = k_of(m, scene.inertia)
    return _nu(scene.density, T, m, k, a, gamma_T, integrals(a, k).J1)


def _nu(n, T, m, k, a, gamma_T, J1):
    """nu = n L sqrt(2/pi) s0 J1 in units of 1/(L sqrt(M/T)), vectorised."""
    s0 = np.sqrt(T * (M + m * gamma_T) / (m * M))
    return n * L * math.sqrt(2.0 / math.pi) * s0 * J1 * (L * np.sqrt(M / T))
