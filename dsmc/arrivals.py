"""The fed encounter rung: the encounter operator fed the arrivals the MD measured.

Between the encounter limit (rung 3: every point that enters the needle's disk comes from
the equilibrium bath at T) and the MD at density n (rung 4) lies one question: how much of
MD − encounter is the *changed bath* the needle meets (entries of points that are slower
or faster than the equilibrium flux's, some of them returning after an earlier contact),
and how much the rest (encounters that overlap, correlations between the needle and the
points that return)? The fed rung answers the first: each encounter is still a two-body
encounter with a point that is then forgotten, but the points enter as the MD measured.

The fed bath is the superposition of two independent arrival processes, each the
equilibrium entry flux of a Maxwellian bath (isotropic, ``needlebath._arrivals``):

* fresh points (never touched the needle) at T_f = T x tau_f, density n_f,
* returning points (touched it before) at T_r = T x tau_r, density n_r.

A flux-Maxwellian at T_c enters the disk of a needle moving at V at the rate
n_c L sd_c f1(abs(V)/sd_c) and brings kinetic energy at the rate n_c L (m sd_c^3/2)
f2(abs(V)/sd_c) (sd_c = sqrt(T_c/m), ``needlebath._flux``). The targets (:class:`Arrivals`) are
what the MD measured with the estimators of :mod:`needlebath.arrival_measures`, over the
needle's actual motion; the fed rung tallies its own entries with the same estimators
(``EncounterResult.arrival_*``) and must reproduce them. Into a moving disk a cold flux's
entry rate grows faster with abs(V) than a warm one's, so the processes that reproduce the
targets depend on the needle's speed distribution P(abs(V)): over P the expected measures are

    T_fresh = [K(tau_f) / F(tau_f)] / [K(1) / F(1)],   likewise T_returning with tau_r,
    f = n_r F(tau_r) / (n_f F(tau_f) + n_r F(tau_r)),  flux = (n_f F(tau_f) + n_r F(tau_r)) / (n F(1)),

with F(tau) = <sd_c f1(abs(V)/sd_c)>_P and K(tau) = <(m sd_c^3/2) f2(abs(V)/sd_c)>_P. :func:`solve`
inverts them for (tau_f, n_f, tau_r, n_r) given P; :func:`needlebath.dsmc.run` measures P in a
pilot run (its replicas' second streams) at the processes of a needle at rest
(:func:`at_rest`: tau_c = the target temperatures, shares f and 1 − f), solves, and runs
the production at the solved processes (``EncounterResult.arrival_processes``). Where the
solution does not depend on P (every drawn process at the bath temperature) no pilot runs.

What the rung does not carry: the angular and speed distribution of the entries beyond
their mean energy, any correlation of an entry with the needle's state (a returning point
comes back to the needle that cooled it), and overlapping encounters; they stay in
MD − fed (the *remainder*).

A constant factor on both rates (``flux``) only rescales the clock: every dwell time of the
needle is divided by it, so the time averages do not change (tests/test_fed_encounter.py).
The gammas depend on the temperatures and f alone, and are homogeneous of degree one in
(T_f, T_r): gamma(c T_f, c T_r, f) = c gamma(T_f, T_r, f) (the encounter limit scales with
the bath temperature; time is rescaled by sqrt(c)).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import brentq

from needlebath._flux import flux_moments_array
from needlebath.scene import M, InputError, check_number

__all__ = ["Arrivals", "ArrivalProcesses", "MD_FIELDS", "from_record", "input_error", "at_rest", "solve",
           "expected_measures", "needs_pilot"]

#: The MD record's fields that feed the rung, by :class:`Arrivals` field.
MD_FIELDS = {"flux": "arrival_flux", "fresh_temperature": "arrival_temperature_fresh",
             "returning_temperature": "arrival_temperature_returning", "returning_fraction": "returning_fraction"}


@dataclasses.dataclass(frozen=True)
class Arrivals:
    """The arrivals the fed rung must reproduce: the MD's arrival measures
    (:mod:`needlebath.arrival_measures`, over the needle's actual motion).

    Parameters
    ----------
    flux : float
        ``arrival_flux``: entries over the equilibrium bath's entries into the disk moving
        at the needle's velocity (> 0; only sets the clock).
    fresh_temperature : float
        ``arrival_temperature_fresh``: the fresh entries' mean kinetic energy over the
        equilibrium bath's entries' at the needle's velocities (> 0).
    returning_temperature : float
        ``arrival_temperature_returning``: the same for the returning entries (> 0).
    returning_fraction : float
        ``returning_fraction`` f, the share of the entries by returning points, in [0, 1].

    ``Arrivals()`` is the equilibrium bath: the fed rung is then the plain encounter limit
    (bit for bit: with f = 0 the returning process is not drawn).
    """

    flux: float = 1.0
    fresh_temperature: float = 1.0
    returning_temperature: float = 1.0
    returning_fraction: float = 0.0

    def __post_init__(self):
        checked = {
            "flux": check_number("arrivals flux", self.flux, low=0.0),
            "fresh_temperature": check_number("arrivals fresh_temperature", self.fresh_temperature, low=0.0),
            "returning_temperature": check_number("arrivals returning_temperature", self.returning_temperature,
                                                  low=0.0),
            "returning_fraction": check_number("arrivals returning_fraction", self.returning_fraction, low=0.0,
                                               high=1.0, low_open=False, high_open=False),
        }
        for key, value in checked.items():
            object.__setattr__(self, key, value)

    def to_dict(self) -> dict:
        """The fields as a dict (the record's ``arrivals``).

        Returns
        -------
        dict
            ``flux``, ``fresh_temperature``, ``returning_temperature``, ``returning_fraction``.
        """
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d) -> "Arrivals":
        """From a dict of the fields (the record's ``arrivals``); unknown keys are an InputError.

        Parameters
        ----------
        d : dict or Arrivals
            The fields (missing ones take their defaults); an :class:`Arrivals` is returned as
            it is.

        Returns
        -------
        Arrivals
            The arrivals, checked.

        Raises
        ------
        InputError
            For a value that is not a dict or an Arrivals, an unknown field, or a value out of
            its range.
        """
        if isinstance(d, Arrivals):
            return d
        if not isinstance(d, dict):
            raise InputError(f"arrivals must be a needlebath.dsmc.Arrivals or a dict of its fields, got {d!r}")
        extra = set(d) - {f.name for f in dataclasses.fields(cls)}
        if extra:
            raise InputError(f"unknown arrivals field(s): {', '.join(sorted(extra))}")
        return cls(**d)

    @property
    def mean_temperature(self) -> float:
        """T_eff / T = (1 − f) T_f/T + f T_r/T, the entries' mean temperature ratio at V = 0."""
        f = self.returning_fraction
        return (1.0 - f) * self.fresh_temperature + f * self.returning_temperature


@dataclasses.dataclass(frozen=True)
class ArrivalProcesses:
    """The two equilibrium fluxes the fed rung draws its entries from (module docstring).

    Parameters
    ----------
    fresh_density : float
        n_f / n (>= 0; 0: the process is not drawn).
    fresh_temperature : float
        tau_f = T_f / T of the fresh process (> 0).
    returning_density : float
        n_r / n (>= 0; 0: the process is not drawn).
    returning_temperature : float
        tau_r = T_r / T of the returning process (> 0).
    """

    fresh_density: float = 1.0
    fresh_temperature: float = 1.0
    returning_density: float = 0.0
    returning_temperature: float = 1.0

    def kernel_rates(self):
        """The kernel's parameters of the two processes.

        Returns
        -------
        tuple of float
            (n_f/n, sqrt(T_f/T), n_r/n, sqrt(T_r/T)).
        """
        return (self.fresh_density, math.sqrt(self.fresh_temperature), self.returning_density,
                math.sqrt(self.returning_temperature))

    def to_dict(self) -> dict:
        """The fields as a dict (the record's ``arrival_processes``).

        Returns
        -------
        dict
        """
        return dataclasses.asdict(self)


def at_rest(arrivals: Arrivals) -> ArrivalProcesses:
    """The processes that reproduce ``arrivals`` for a needle at rest: tau_c the target
    temperatures, entry rates n_c L sd_c sqrt(pi/2) in the shares 1 − f and f of
    flux x n L E|u| (the pilot's processes, and the exact answer when no pilot is needed).

    Parameters
    ----------
    arrivals : Arrivals
        The targets.

    Returns
    -------
    ArrivalProcesses
    """
    a = arrivals
    f = a.returning_fraction
    return ArrivalProcesses((1.0 - f) * a.flux / math.sqrt(a.fresh_temperature), a.fresh_temperature,
                            f * a.flux / math.sqrt(a.returning_temperature), a.returning_temperature)


def needs_pilot(arrivals: Arrivals) -> bool:
    """Whether the processes depend on the needle's speed distribution: they do unless every
    drawn process is at the bath temperature (then :func:`at_rest` is exact).

    Parameters
    ----------
    arrivals : Arrivals
        The targets.

    Returns
    -------
    bool
    """
    f = arrivals.returning_fraction
    return ((f < 1.0 and arrivals.fresh_temperature != 1.0) or (f > 0.0 and arrivals.returning_temperature != 1.0))


def _moments(tau, speeds, weights, scene):
    """F(tau), K(tau) of the module docstring over the speed distribution (speeds in units of
    sqrt(T/M), weights summing to anything)."""
    sd = math.sqrt(tau * scene.temperature / scene.mass_ratio)
    v = speeds * math.sqrt(scene.temperature / M)
    f1, f2 = flux_moments_array(v / sd)
    return sd * float(np.dot(weights, f1)), 0.5 * scene.mass_ratio * sd ** 3 * float(np.dot(weights, f2))


def expected_measures(processes: ArrivalProcesses, speeds, weights, scene) -> dict:
    """The arrival measures the fed rung drawing ``processes`` makes, in expectation, for a
    needle whose speeds are distributed as ``weights`` over ``speeds`` (module docstring).

    Parameters
    ----------
    processes : ArrivalProcesses
        The two fluxes drawn.
    speeds, weights : ndarray
        Needle speeds abs(V) / sqrt(T/M) and the time spent at each (any normalisation).
    scene : Scene
        Mass ratio and temperature of the bath.

    Returns
    -------
    dict
        ``arrival_flux``, ``arrival_temperature_fresh``, ``arrival_temperature_returning``,
        ``returning_fraction``, ``arrival_temperature``.
    """
    F0, K0 = _moments(1.0, speeds, weights, scene)
    Ff, Kf = _moments(processes.fresh_temperature, speeds, weights, scene)
    Fr, Kr = _moments(processes.returning_temperature, speeds, weights, scene)
    ef, er = processes.fresh_density * Ff, processes.returning_density * Fr
    e0 = K0 / F0
    return {"arrival_flux": (ef + er) / F0,
            "arrival_temperature_fresh": Kf / Ff / e0, "arrival_temperature_returning": Kr / Fr / e0,
            "returning_fraction": er / (ef + er),
            "arrival_temperature": (processes.fresh_density * Kf + processes.returning_density * Kr) / (ef + er) / e0}


def _temperature_for(target, speeds, weights, scene, e0):
    """tau whose flux's mean entry energy over the equilibrium one's is ``target``."""
    if target == 1.0:
        return 1.0

    def excess(log_tau):
        F, K = _moments(math.exp(log_tau), speeds, weights, scene)
        return math.log(K / F / e0) - math.log(target)

    lo, hi = math.log(target) - 1.0, math.log(target) + 1.0
    while excess(lo) > 0:
        lo -= 1.0
    while excess(hi) < 0:
        hi += 1.0
    return math.exp(brentq(excess, lo, hi, xtol=1e-14, rtol=1e-14))


def solve(arrivals: Arrivals, speeds, weights, scene) -> ArrivalProcesses:
    """The processes whose expected measures over the speed distribution (``weights`` over
    ``speeds`` = abs(V) / sqrt(T/M)) equal ``arrivals`` (module docstring): tau_c by a root of
    the mean entry energy, then the densities by the shares and the flux.

    Parameters
    ----------
    arrivals : Arrivals
        The targets.
    speeds, weights : ndarray
        The needle's time-weighted speed distribution (e.g. a pilot run's, the bins of
        ``encounter.X_SPEED_TIME``).
    scene : Scene
        Mass ratio and temperature of the bath.

    Returns
    -------
    ArrivalProcesses
    """
    speeds = np.asarray(speeds, dtype=float)
    weights = np.asarray(weights, dtype=float)
    F0, K0 = _moments(1.0, speeds, weights, scene)
    e0 = K0 / F0
    f = arrivals.returning_fraction
    tau_f = _temperature_for(arrivals.fresh_temperature, speeds, weights, scene, e0) if f < 1.0 else 1.0
    tau_r = _temperature_for(arrivals.returning_temperature, speeds, weights, scene, e0) if f > 0.0 else 1.0
    Ff = _moments(tau_f, speeds, weights, scene)[0]
    Fr = _moments(tau_r, speeds, weights, scene)[0]
    return ArrivalProcesses((1.0 - f) * arrivals.flux * F0 / Ff, tau_f, f * arrivals.flux * F0 / Fr, tau_r)


def from_record(rec) -> Arrivals | None:
    """The arrivals an MD record measured (its ``arrival_flux``, ``arrival_temperature_fresh``,
    ``arrival_temperature_returning``, ``returning_fraction``), or None when it lacks any of them
    (or holds a value outside their ranges). A returning temperature is irrelevant without
    returning points: with f = 0 it is taken as 1 when the record has none.

    Parameters
    ----------
    rec : dict or None
        An MD record (:func:`needlebath.result.record`).

    Returns
    -------
    Arrivals or None
        The measured arrivals.
    """
    if not rec:
        return None
    values = {name: rec.get(key) for name, key in MD_FIELDS.items()}
    if values["returning_fraction"] == 0.0 and values["returning_temperature"] is None:
        values["returning_temperature"] = 1.0
    if any(v is None for v in values.values()):
        return None
    try:
        return Arrivals(**values)
    except InputError:
        return None


def input_error(rec, arrivals: Arrivals, gamma: float) -> float:
    """The error a fed gamma inherits from the MD's statistical errors of its inputs.

    First order in the errors: err^2 = g^T C g, with C the covariance of the MD's estimates
    of (T_f, T_r, f) (their errors and the correlations the MD record carries in
    ``arrival_correlation``: both temperatures share the denominator of the equilibrium
    entry energy, T_r and f the returning entries) and g the sensitivity of gamma to them,
    g = gamma / T_eff x (1 − f, f, T_r − T_f), T_eff = (1 − f) T_f + f T_r
    (:attr:`Arrivals.mean_temperature`). Its part along a common temperature shift is exact
    (gamma is homogeneous of degree one in T_f, T_r); the split between T_f and T_r by the
    entry shares 1 − f and f is the energy balance of independent entries, measured with
    the self-consistent rung in tests/test_fed_encounter.py (the returning points weigh
    their share). The flux does not enter (it only sets the clock).

    Parameters
    ----------
    rec : dict
        The MD record, with ``arrival_temperature_fresh_err``,
        ``arrival_temperature_returning_err``, ``returning_fraction_err`` (a missing one
        counts as 0) and ``arrival_correlation`` (missing: uncorrelated).
    arrivals : Arrivals
        The targets the fed rung reproduced.
    gamma : float
        The fed rung's gamma_T or gamma_R.

    Returns
    -------
    float
        The standard error gamma inherits.
    """
    a = arrivals
    f = a.returning_fraction
    names = ("fresh_temperature", "returning_temperature", "returning_fraction")
    err = np.array([float(rec.get(f"{MD_FIELDS[name]}_err") or 0.0) for name in names])
    corr = rec.get("arrival_correlation") or {}
    C = np.diag(err * err)
    for i in range(3):
        for j in range(i + 1, 3):
            rho = corr.get(f"{MD_FIELDS[names[i]]}:{MD_FIELDS[names[j]]}")
            if rho is not None and math.isfinite(rho):
                C[i, j] = C[j, i] = rho * err[i] * err[j]
    g = abs(gamma) / a.mean_temperature * np.array([1.0 - f, f, a.returning_temperature - a.fresh_temperature])
    return math.sqrt(max(float(g @ C @ g), 0.0))
