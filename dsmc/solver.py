"""Public DSMC entry points: :func:`run` (stationary temperatures, error bars, histograms)
and :func:`relax` (ensemble relaxation from given temperatures), with either collision
operator: ``contact`` (rung 2 of the ladder, the paper's Boltzmann equation, kernels in
:mod:`needlebath.dsmc.kernel`) or ``encounter`` (rung 3, its exact dilute limit: the whole
two-body encounter with a fresh point, :mod:`needlebath.dsmc.encounter`).

Units: reduced, M = L = k_B = 1; velocities in L/time, omega in 1/time with time in the
absolute reduced unit; times given to and reported by this module are in units of
L sqrt(M/T) (identical when T = 1). The collision rate density is n |g| dlambda.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time as _time
from concurrent.futures import ThreadPoolExecutor, wait, FIRST_EXCEPTION
from numbers import Integral, Real

import numpy as np

from needlebath.dsmc import encounter as E
from needlebath.dsmc import kernel as K
from needlebath.dsmc.analysis import blocking_from_levels, blocking_plateau, replica_estimate
from needlebath._rng import PyXoshiro, seed_states
from needlebath.result import Cost, EnsembleRelaxation, Estimate, Histogram, Provenance, record
from needlebath.scene import InputError, Scene, check_number, check_times

__all__ = ["run", "relax", "DSMCResult", "EncounterResult", "DSMCRelaxation", "AutocorrelationTime",
           "RATES", "OPERATORS", "MAX_COLLISIONS", "MAX_CONTACT_BUDGET", "time_scales", "burn_in_plan"]

#: Rate methods: the exact thinning, and the paper's frozen-rate approximation.
RATES = ("exact", "frozen")
#: Collision operators: ``contact`` (the paper's single-contact Boltzmann equation) and
#: ``encounter`` (its exact dilute limit: every contact of a two-body encounter).
OPERATORS = ("contact", "encounter")
#: Largest contact budget of one encounter accepted (a capped encounter costs that many
#: contacts, ~1e-7 s each).
MAX_CONTACT_BUDGET = 10**9
#: Largest total collision count accepted (beyond it a run would take days).
MAX_COLLISIONS = 10**12
#: Replicas of :func:`relax` (a few doubles each) and of :func:`run` (each keeps its own
#: blocking accumulator, ~6 kB, until the analysis: 1e4 replicas ~ 60 MB).
MAX_REPLICAS = 100_000
MAX_RUN_REPLICAS = 10_000
MAX_WORKERS = 1024
#: Largest burn-in accepted, in collisions per replica (~1 min of one core).
MAX_BURN_IN_COLLISIONS = 10**9
#: Fewest collisions of a default burn-in (per replica).
MIN_BURN_IN_COLLISIONS = 1000
#: Largest mean turn of the needle between two collisions, in radians: beyond it the
#: orientation at a collision is lost to rounding (theta = omega t, relative error 1e-16).
MAX_TURN_PER_FLIGHT = 1e10
#: Below this many replicas the replica spread is a poor error estimate (for R = 4 the
#: replica standard error has 3 degrees of freedom: 2.7 % of runs fell outside 4 sigma in
#: 150 seeds); the error bar is then the larger of it and the pooled blocking error.
FEW_REPLICAS = 10
#: Replica and blocking errors differing by more than this factor raise a warning.
ERROR_DISAGREEMENT = 2.0
#: Collisions per kernel call: bounds the time between progress reports.
CHUNK = 1 << 20
#: Histogram bins and half-widths (in units of sqrt(T/M) for velocities, sqrt(T/I) for omega).
HIST_BINS = 120
HIST_SPAN = 6.0
#: Burn-in in units of the slowest relaxation time.
BURN_IN_RELAXATION_TIMES = 10.0  # (the start is the stationary Gaussian state: ample)
#: Base time bin of the blocking grid, in mean free times (finer when histograms are
#: sampled at the grid times; coarser bins cost less: a bin boundary is a branch and a push).
BIN_FREE_TIMES = 8.0
BIN_FREE_TIMES_HISTOGRAMS = 2.0

_compiled = set()
_compile_lock = threading.Lock()


@dataclasses.dataclass(frozen=True)
class AutocorrelationTime:
    """Integrated autocorrelation time of one time-averaged quantity."""

    time: float
    """tau = int_0^inf rho(t) dt, in units of L sqrt(M/T) (Var(mean) = 2 tau Var(x) / T_run)."""
    collisions: float
    """The same in mean numbers of collisions."""
    independent_samples: float
    """Total simulated time over 2 tau: how many independent samples the run held."""
    error_blocking: float
    """Standard error of the time average from blocking (all replicas pooled)."""
    converged: bool
    """False when a replica was too short for its blocking plateau (tau underestimated)."""
    degrees_of_freedom: int = 0
    """Of the pooled blocking error: sum over replicas of (blocks at the plateau - 1)."""


@dataclasses.dataclass(frozen=True)
class DSMCResult:
    """Stationary temperature ratios of the needle from the DSMC.

    gamma_T = <M v^2>/(2T) and gamma_R = <I omega^2>/T are time averages (sum E dt / sum dt
    over free flights), pooled over independent replicas; their error bars are the standard
    errors of the replica means (weighted by each replica's simulated time), or, with fewer
    than 10 replicas, the larger of that and the pooled blocking error (``error_bars``
    says which, with its degrees of freedom).
    """

    scene: Scene
    gamma_T: Estimate
    gamma_R: Estimate
    cost: Cost
    provenance: Provenance
    autocorrelation_time: dict
    """``{"gamma_T": AutocorrelationTime, "gamma_R": AutocorrelationTime}``."""
    burn_in: dict
    """Burn-in per replica: ``time`` (L sqrt(M/T)), ``collisions`` (mean per replica),
    ``total_collisions`` (all replicas; not in ``cost.collisions``), ``expected_collisions``
    (the up-front estimate), ``relaxation_time`` and how it was chosen (``rule``,
    ``relaxation_time_source``), ``start`` gammas and ``start_rule``."""
    histograms: dict | None
    """``{"v_normal", "v_axial", "omega"}`` -> Histogram, or None."""
    replicas: int
    rate: str
    workers: int
    replica_gamma_T: np.ndarray
    """Per-replica time averages of gamma_T, shape (replicas,)."""
    replica_gamma_R: np.ndarray
    collision_frequency: Estimate
    """Collisions per unit time (L sqrt(M/T)) per needle: compare ``theory.collision_frequency``."""
    error_bars: dict = dataclasses.field(default_factory=dict)
    """Per quantity: ``method`` ("replicas" or "blocking": which error is reported),
    ``degrees_of_freedom`` of it, ``replica_error``, ``blocking_error`` and their ``ratio``."""
    warnings: tuple = ()
    """Readable warnings about the error bars (disagreeing estimates, unconverged blocking)."""
    operator: str = "contact"
    """Collision operator: ``contact`` (the paper's equation) or ``encounter`` (its dilute limit)."""

    @property
    def cost_burn_in_collisions(self) -> int:
        """Collisions spent in burn-in, all replicas (not in ``cost.collisions``)."""
        return int(self.burn_in.get("total_collisions", 0))

    @property
    def slowest_autocorrelation_time(self) -> AutocorrelationTime:
        return max(self.autocorrelation_time.values(), key=lambda a: a.time)

    def to_dict(self) -> dict:
        extra = {
            "autocorrelation_time": {k: dataclasses.asdict(v) for k, v in self.autocorrelation_time.items()},
            "burn_in": self.burn_in,
            "replicas": self.replicas,
            "rate": self.rate,
            "workers": self.workers,
            "collision_frequency": self.collision_frequency,
            "error_bars": self.error_bars,
            "warnings": list(self.warnings),
            "burn_in_collisions": self.cost_burn_in_collisions,
            "operator": self.operator,
        }
        extra.update(self._extra_fields())
        if self.histograms is not None:
            extra["histograms"] = self.histograms
        return record(self.scene, self.provenance, self.gamma_T, self.gamma_R, self.cost, **extra)

    def _extra_fields(self) -> dict:
        return {}


@dataclasses.dataclass(frozen=True)
class EncounterResult(DSMCResult):
    """A :class:`DSMCResult` of the encounter operator (``operator="encounter"``), the exact
    dilute limit of the explicit bath (:mod:`needlebath.dsmc.encounter`).

    An *encounter* is the entry of a fresh point into the disk of radius L/2 around the
    needle centre, followed to its exit; ``cost.collisions`` (the ``collisions`` argument
    of :func:`run`) counts the encounters with at least one contact, and
    ``cost.collisions_per_second`` is per wall second. Per-replica ratios are pooled with
    :func:`needlebath.dsmc.analysis.replica_estimate` (error bar: the replica standard
    error; NaN with one replica). The contact counters follow the MD's definitions
    (``explicit_md._kernel._collide``): a *hop* is a contact raised to v_c that arrived
    slower than 2 v_c; every other contact is a *collision*, and a *recollision* when the
    point already touched the needle. With ``collapse="slide"`` there are no hops: every
    contact is a collision, and a sliding phase (``slides_per_collision``) is not one.
    """

    collapse: str = "hops"
    """Collapse model: ``"slide"`` (the exact sliding phase, entered below the snap speed
    v_s) or ``"hops"`` (elastic hops at the floor v_c, the MD's regularisation)."""
    collapse_speed: float = 0.0
    """v_c of the hop regularisation, units of sqrt(T/M) (the MD's ``collapse_speed``); 0
    with ``collapse="slide"``."""
    snap_speed: float = 0.0
    """v_s of the sliding model, units of sqrt(T/M); 0 with ``collapse="hops"``."""
    slides_per_collision: Estimate = Estimate(math.nan, math.nan)
    """Sliding phases / collisions (0 with ``collapse="hops"``)."""
    contact_budget: int = 0
    """Contacts allowed in one encounter."""
    encounters: int = 0
    """Entries into the disk (after burn-in, all replicas), with or without a contact."""
    contacts_per_encounter: Estimate = Estimate(math.nan, math.nan)
    """Contacts (hops included) per encounter with at least one contact (per collision)."""
    contacts_per_entry: Estimate = Estimate(math.nan, math.nan)
    """Contacts (hops included) per entry."""
    recollision_fraction: Estimate = Estimate(math.nan, math.nan)
    """Recollisions / collisions, hops excluded from both (the MD's ``recollision_fraction``)."""
    hops_per_collision: Estimate = Estimate(math.nan, math.nan)
    """Hops of sustained contacts / collisions (the MD's ``hops_per_collision``)."""
    miss_fraction: Estimate = Estimate(math.nan, math.nan)
    """Fraction of the entries with no contact."""
    encounter_time: Estimate = Estimate(math.nan, math.nan)
    """Mean duration tau_e of an encounter (entry to exit of the disk, over all entries), in
    L sqrt(M/T). It takes no time on the operator's clock."""
    overlap_density: Estimate = Estimate(math.nan, math.nan)
    """n* L^2 = 1 / (c tau_e), where c = entries per unit time per unit density (c =
    L E|u - v| averaged over the stationary state): by Little's law the disk holds on
    average n c tau_e points in encounter, one at n = n*. Independent of the scene's n;
    the dilute limit needs n << n* (PHYSICS.md: encounters overlap when n L E|u - v| tau_e
    is no longer small). Pooled over replicas: n sum(T_run) / sum(encounter durations)
    (the replicas' ratios weighted by their summed durations), its error from the
    replicas' spread."""
    capped_encounters: int = 0
    """Encounters ended at the contact budget (all replicas, burn-in excluded)."""
    diagnostics: dict = dataclasses.field(default_factory=dict)
    """``suspended_searches`` (first-contact searches resumed after MAXIT steps),
    ``not_approaching_contacts``, ``anomalies`` (contacts off the segment: 0),
    ``encounter_time_hit`` (mean duration of the encounters with a contact, L sqrt(M/T)),
    ``burn_in_capped_encounters``, ``simulated_time`` (production time summed over the
    replicas, L sqrt(M/T)); with ``collapse="slide"`` also ``slides``, ``tip_exits`` and
    ``lift_offs`` (how the slides ended), ``releases`` (contacts left at zero normal
    velocity with the face not pushing) and ``slide_time`` (mean duration of a slide,
    L sqrt(M/T))."""

    def _extra_fields(self) -> dict:
        out = {"collapse": self.collapse, "collapse_speed": self.collapse_speed, "snap_speed": self.snap_speed,
               "contact_budget": self.contact_budget,
               "encounters": self.encounters, "capped_encounters": self.capped_encounters,
               "diagnostics": self.diagnostics}
        for name in ("contacts_per_encounter", "contacts_per_entry", "recollision_fraction",
                     "hops_per_collision", "slides_per_collision", "miss_fraction", "encounter_time",
                     "overlap_density"):
            est = getattr(self, name)
            out[name] = est.value
            out[name + "_err"] = est.error
        return out


# --- input checks --------------------------------------------------------------------

def _count(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (Integral, Real)):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    if isinstance(value, Real) and not isinstance(value, Integral):
        if not math.isfinite(value) or value != int(value):
            raise InputError(f"{name} must be a whole number, got {value!r}")
    x = int(value)
    if not low <= x <= high:
        raise InputError(f"{name} must be in [{low}, {high:.3g}], got {x}")
    return x


def _check_common(scene, replicas, seed, workers, rate, progress, operator="contact"):
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a needlebath.Scene, got {type(scene).__name__}")
    replicas = _count("replicas", replicas, 1, MAX_REPLICAS)
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))  # the cores this process may use
        except (AttributeError, OSError):
            workers = os.cpu_count() or 1
    workers = _count("workers", workers, 1, MAX_WORKERS)
    if rate not in RATES:
        raise InputError(f"rate must be one of {', '.join(RATES)}, got {rate!r}")
    if operator not in OPERATORS:
        raise InputError(f"operator must be one of {', '.join(OPERATORS)}, got {operator!r}")
    if operator == "encounter" and rate == "frozen":
        raise InputError("rate='frozen' approximates the contact operator's free flights; the encounter "
                         "operator has none (its waits are exact): use rate='exact'")
    if progress is not None and not callable(progress):
        raise InputError("progress must be a callable taking the fraction done, or None")
    return replicas, int(seed), workers


# --- rates of the energy balance (for burn-in and the time grid) ---------------------

def _gauss_legendre_01(f, n=48):
    x, w = np.polynomial.legendre.leggauss(n)
    x = 0.5 * (x + 1.0)
    return float(np.sum(0.5 * w * f(x)))


def time_scales(scene: Scene, gamma_T: float = 1.0, gamma_R: float = 1.0) -> dict:
    """Mean collision frequency and energy relaxation rates of the Gaussian energy balance.

    With s0^2 = T (M + m gamma_T)/(m M), D0 = 1/m + 1/M, k = L^2/(4 I D0) and a from eq (16):
    nu = n L sqrt(2/pi) s0 J1, J1 = int_0^1 sqrt(1 + a k x^2) dx (collisions per unit time);
    nu_T = n L 2 sqrt(2/pi) (1+alpha) s0 I1 / (M D0) and
    nu_R = 2 n L (L^2/4) 2 sqrt(2/pi) (1+alpha) s0 I3 / (I D0) (the loss rates of the energy
    balance, theory.relaxation); rotation_time = sqrt(I / (gamma_R T)) (the axial velocity
    only relaxes by rotation). Rates per absolute reduced time unit (M = L = 1); they are
    per L sqrt(M/T) when T = 1.
    """
    n, m, inertia, alpha, temp = scene.density, scene.mass_ratio, scene.inertia, scene.alpha, scene.temperature
    mM = 1.0
    d0 = 1.0 / m + 1.0 / mM
    k = scene.k
    a = gamma_R * (mM + m) / (mM + m * gamma_T)
    s0 = math.sqrt(temp * (mM + m * gamma_T) / (m * mM))
    c = 2.0 * math.sqrt(2.0 / math.pi) * (1.0 + alpha) * s0 / d0
    i1 = _gauss_legendre_01(lambda x: np.sqrt(1 + a * k * x * x) / (1 + k * x * x))
    i3 = _gauss_legendre_01(lambda x: x * x * np.sqrt(1 + a * k * x * x) / (1 + k * x * x))
    j1 = _gauss_legendre_01(lambda x: np.sqrt(1 + a * k * x * x))
    return {
        "collision_frequency": n * K.L * math.sqrt(2.0 / math.pi) * s0 * j1,
        "nu_T": n * K.L * c * i1 / mM,
        "nu_R": 2.0 * n * K.L * (K.L ** 2 / 4.0) * c * i3 / inertia,
        "rotation_time": math.sqrt(inertia / (gamma_R * temp)),
    }


def burn_in_plan(scene: Scene, operator: str = "contact") -> dict:
    """Default start and burn-in of a replica, from the Gaussian theory.

    With ``operator="encounter"`` the rotation time is not a relaxation time (the
    orientation is uniform at every encounter, so the axial velocity does not wait for the
    needle to turn): the relaxation time is the energy time alone, and the start and rates
    are those of the contact theory (the encounter's own stationary state differs by up to
    tens of per cent at small alpha; ten relaxation times absorb it).

    The start is the Maxwellian at the theory's stationary (gamma_T, gamma_R), so only the
    small non-Gaussian deviation has to relax. The relaxation time is the larger of the
    slowest decay time of the linearised energy balance (1/|slowest eigenvalue| of the
    Jacobian of ``theory.relaxation.rates`` at the stationary point; the loss rates alone
    are not decay times: for alpha = 0.9, m/M = 100 the slowest mode is 15 x slower than
    the loss rate of gamma_T) and the rotation time sqrt(I/(gamma_R T)) (the axial velocity
    only relaxes as the needle turns). The burn-in is BURN_IN_RELAXATION_TIMES of it, and
    at least MIN_BURN_IN_COLLISIONS collisions. Where the theory is outside its validated
    range (k > theory.gaussian.K_MAX) the start is the bath temperature and the energy time
    is 10 x the slowest decay time at the bath temperature (cruder; ``source`` says so).

    Returns a dict: ``start`` (gamma_T0, gamma_R0), ``relaxation_time``, ``energy_time``,
    ``rotation_time`` and ``time`` (burn-in), all in absolute time units (M = L = 1), the
    collision frequency ``nu`` there, the estimated burn-in ``collisions`` per replica and
    ``source``.
    """
    from needlebath.theory.gaussian import solve
    from needlebath.theory.relaxation import relaxation_times

    time_unit = math.sqrt(K.M / scene.temperature) * K.L
    try:
        st = solve(scene)
        start = (st.gamma_T, st.gamma_R)
        energy = relaxation_times(scene)[0] * time_unit
        source = "theory: slowest eigenvalue of the linearised energy balance"
    except InputError:
        # k > K_MAX: no validated stationary state. The slowest decay time at the bath
        # temperature underestimates the one near the stationary state (by ~8 x at
        # I/(ML^2) = 1e-7..1e-10, M = m, where both can be computed): take 10 x it
        start = (1.0, 1.0)
        sc = time_scales(scene)
        energy = max(1.0 / min(sc["nu_T"], sc["nu_R"]),
                     10.0 * relaxation_times(scene, 1.0, 1.0)[0] * time_unit)
        source = ("10 x the slowest decay time of the linearised energy balance at the bath "
                  "temperature (the theory is outside its validated k range)")
    scales = time_scales(scene, *start)
    rotation = scales["rotation_time"]
    tau = energy if operator == "encounter" else max(energy, rotation)
    nu = scales["collision_frequency"]
    burn = max(BURN_IN_RELAXATION_TIMES * tau, MIN_BURN_IN_COLLISIONS / nu)
    return {"start": start, "relaxation_time": tau, "energy_time": energy, "rotation_time": rotation,
            "time": burn, "nu": nu, "collisions": burn * nu, "source": source}


def _check_feasible(scene, plan, burn_time, operator="contact"):
    """InputError when a replica's burn-in would be absurdly long, or (contact operator) the
    needle turns so far between collisions that its orientation is lost to rounding (the
    encounter operator draws a fresh orientation at each encounter)."""
    nu = plan["nu"]
    turn = 1.0 / (plan["rotation_time"] * nu)  # radians per mean free flight
    if operator == "contact" and not turn <= MAX_TURN_PER_FLIGHT:
        raise InputError(f"density n L^2 = {scene.density:.3g} is too small: the needle turns ~{turn:.2g} rad "
                         f"between collisions (more than {MAX_TURN_PER_FLIGHT:.0e}), so its orientation at "
                         "a collision is lost to rounding")
    coll = burn_time * nu
    if not coll <= MAX_BURN_IN_COLLISIONS:
        if plan["energy_time"] >= plan["rotation_time"] or operator == "encounter":
            if scene.mass_ratio < 1e-2:
                why = (f"a bath point changes the needle's energy by a fraction ~ m/M = "
                       f"{scene.mass_ratio:.3g} per collision")
            elif scene.inertia > 1e2:
                why = f"the needle barely turns (I/(ML^2) = {scene.inertia:.3g})"
            else:
                why = "the slowest energy mode relaxes over that many collisions"
        else:
            why = (f"the axial velocity relaxes only by rotation, one turn per ~{plan['rotation_time'] * nu:.2g} "
                   f"collisions (n L^2 = {scene.density:.3g}, I/(ML^2) = {scene.inertia:.3g})")
        raise InputError(f"burn-in would need {coll:.2g} collisions per replica (limit "
                         f"{MAX_BURN_IN_COLLISIONS:.0e}): {why}")
    return coll


# --- replicas ------------------------------------------------------------------------

def _params(scene, rate, h, histograms, operator="contact", collapse_speed=0.0, budget=0, collapse="hops",
            snap_speed=0.0):
    p = np.zeros(E.PARAM_SIZE if operator == "encounter" else K.PARAM_SIZE)
    if operator == "encounter":
        p[E.P_VC] = collapse_speed * math.sqrt(scene.temperature / K.M)  # as the MD's fp[P_VC]
        p[E.P_BUDGET] = budget
        p[E.P_COLLAPSE] = E.COLLAPSE_MODELS[collapse]
        p[E.P_VS] = snap_speed * math.sqrt(scene.temperature / K.M)
    p[K.P_N] = scene.density
    p[K.P_M] = scene.mass_ratio
    p[K.P_I] = scene.inertia
    p[K.P_ALPHA] = scene.alpha
    p[K.P_T] = scene.temperature
    p[K.P_H] = h
    p[K.P_FROZEN] = 1.0 if rate == "frozen" else 0.0
    p[K.P_HIST] = 1.0 if histograms else 0.0
    p[K.P_VMAX] = HIST_SPAN * math.sqrt(scene.temperature / K.M)
    p[K.P_WMAX] = HIST_SPAN * math.sqrt(scene.temperature / scene.inertia)
    return p


#: Words of padding on each side of the arrays that a replica's kernel writes at every
#: flight (its generator state and its needle state): a cache line, so that two threads
#: never write the same line. Rows of one (replicas, 4) state array share lines, and that
#: false sharing made two workers slower than one (1e7 collisions, 2 replicas: 2.0-2.3 s
#: wall and 3.5-4.3 CPU s against 1.2-1.3 s on one worker, measured in one run).
_PAD_WORDS = 8


def _private(a):
    """A copy of the 1-D array ``a`` in a buffer of its own, a cache line of padding on
    each side (see ``_PAD_WORDS``)."""
    buf = np.zeros(a.size + 2 * _PAD_WORDS, dtype=a.dtype)
    out = buf[_PAD_WORDS:_PAD_WORDS + a.size]
    out[:] = a
    return out


def _initial_state(rng_state, scene, gamma_T, gamma_R):
    """Maxwellian needle at (gamma_T, gamma_R), uniform orientation, drawn from the
    replica's own stream (advances ``rng_state`` in place)."""
    py = PyXoshiro(rng_state)
    st = _private(np.zeros(K.STATE_SIZE))
    sv = math.sqrt(gamma_T * scene.temperature / K.M)
    st[K.S_VX] = sv * py.normal()
    st[K.S_VY] = sv * py.normal()
    st[K.S_OMEGA] = math.sqrt(gamma_R * scene.temperature / scene.inertia) * py.normal()
    st[K.S_THETA] = 2.0 * math.pi * py.uniform()
    st[K.S_THETA0] = st[K.S_THETA]
    rng_state[:4] = np.array(py.s, dtype=np.uint64)
    return st


def _frozen_arg(rate):
    return None if rate == "exact" else 1


def _warm(rate, relax=False, operator="contact") -> float:
    """Compile (or load from the cache) the kernel for ``rate`` and ``operator``; seconds it took."""
    key = (rate, relax, operator)
    with _compile_lock:
        if key in _compiled:
            return 0.0
        t0 = _time.perf_counter()
        scene = Scene(0.5)
        rng = seed_states(0, 1)[0].copy()
        st = _initial_state(rng, scene, 1.0, 1.0)
        p = _params(scene, rate, 1.0, True, operator, 0.01, 10)
        if operator == "encounter":
            if relax:
                out = np.zeros((4, 1))
                E.relax_replica(st, rng, p, np.zeros(1), out[0], out[1], out[2], out[3], E.new_tally())
            else:
                E.run_chunk(st, rng, p, *K.new_arrays(4), E.new_tally(), 1, math.inf)
        elif relax:
            out = np.zeros((4, 1))
            K.relax_replica(st, rng, p, np.zeros(1), out[0], out[1], out[2], out[3], _frozen_arg(rate))
        else:
            K.run_chunk(st, rng, p, *K.new_arrays(4), 1, math.inf, _frozen_arg(rate))
        _compiled.add(key)
        return _time.perf_counter() - t0


class _Stopped(Exception):
    """Raised inside a worker when the run was interrupted (Ctrl-C, an error elsewhere)."""


class KernelError(InputError):
    """The kernel could not draw a flight (non-finite state, runaway thinning)."""


def _kernel_check(counts, scene, index, phase):
    code = int(counts[K.C_ERROR])
    if code == 0:
        return
    what = ("the needle's state became non-finite (NaN or inf)" if code == K.ERR_NONFINITE else
            f"a free flight needed more than {K.MAX_CANDIDATES:.0e} thinning candidates")
    raise KernelError(f"DSMC stopped in replica {index} ({phase}): {what}; the scene (n L^2 = "
                      f"{scene.density:.3g}, m/M = {scene.mass_ratio:.3g}, I/(ML^2) = {scene.inertia:.3g}, "
                      f"T = {scene.temperature:.3g}) is outside what the kernel can represent")


def _run_replica(rng_state, scene, params, frozen, collisions, burn_time, burn_expected, start,
                 done, index, stop, tick, operator="contact"):
    """Burn-in to exactly ``burn_time``, then ``collisions`` collisions, in chunks.

    Returns (accumulators, burn-in collisions, CPU seconds, burn-in capped encounters);
    with the encounter operator the accumulators end with the encounter tallies
    (``encounter.X_*``). Chunks bound the time between
    progress reports (``done[index]`` counts burn-in collisions, up to ``burn_expected``,
    plus measured ones; ``tick()`` is called after each chunk when not None) and between
    checks of ``stop``."""
    t_cpu = _time.thread_time()
    st = _initial_state(rng_state, scene, *start)
    nbins = HIST_BINS if params[K.P_HIST] != 0.0 else 1  # no histogram memory unless sampled
    encounter = operator == "encounter"

    def fresh():
        return K.new_arrays(nbins) + ((E.new_tally(),) if encounter else ())

    def step(arrays, chunk, max_time):
        if encounter:
            E.run_chunk(st, rng_state, params, *arrays, chunk, max_time)
        else:
            K.run_chunk(st, rng_state, params, *arrays, chunk, max_time, frozen)

    arrays = fresh()
    # burn-in: the kernel cuts the last flight at burn_time exactly (see K.run_chunk)
    while st[K.S_TIME] < burn_time:
        if stop.is_set():
            raise _Stopped
        step(arrays, CHUNK, burn_time)
        _kernel_check(arrays[1], scene, index, "burn-in")
        done[index] = min(int(arrays[1][K.C_COLL]), burn_expected)
        if tick is not None:
            tick()
    burn_collisions = int(arrays[1][K.C_COLL])
    burn_capped = int(arrays[5][E.X_CAPPED]) if encounter else 0
    burn_expected = done[index]
    st[K.S_TIME] = 0.0
    st[K.S_BINFILL] = st[K.S_BINT] = st[K.S_BINR] = 0.0
    st[K.S_THETA0] = st[K.S_THETA]
    arrays = fresh()
    left = collisions
    while left > 0:
        if stop.is_set():
            raise _Stopped
        chunk = min(CHUNK, left)
        step(arrays, chunk, math.inf)
        _kernel_check(arrays[1], scene, index, "measurement")
        left -= chunk
        done[index] = burn_expected + collisions - left
        if tick is not None:
            tick()
    return arrays, burn_collisions, _time.thread_time() - t_cpu, burn_capped


def _map_threads(func, items, workers, progress, total, done, stop):
    """Run func(item) over items on ``workers`` threads (nogil kernels); results in order.

    An exception in the caller (KeyboardInterrupt) or in a worker sets ``stop``, so the
    other workers end at their next chunk instead of running to completion."""
    if workers == 1 or len(items) == 1:
        out = []
        for it in items:
            out.append(func(it))
            if progress is not None:
                progress(sum(done) / total)
        return out
    pool = ThreadPoolExecutor(max_workers=min(workers, len(items)))
    try:
        futures = [pool.submit(func, it) for it in items]
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_EXCEPTION)
            for f in finished:
                if f.exception() is not None:
                    raise f.exception()
            if progress is not None:
                progress(sum(done) / total)
        return [f.result() for f in futures]
    except BaseException:
        stop.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run(scene: Scene, collisions: int, *, replicas: int = 4, seed: int = 0, workers: int | None = 1,
        rate: str = "exact", operator: str = "contact", histograms: bool = False, progress=None,
        start: tuple[float, float] | None = None, burn_in: float | None = None,
        collapse_speed: float | None = None, contact_budget: int | None = None,
        collapse: str | None = None, snap_speed: float | None = None) -> DSMCResult:
    """Stationary gamma_T, gamma_R of the needle by DSMC of the homogeneous Boltzmann equation.

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio m/M, inertia I/(M L^2), bath density n L^2, temperature T.
    collisions : int
        Total accepted collisions over all replicas after burn-in (split evenly); with the
        encounter operator, encounters with at least one contact.
    replicas : int
        Independent replicas (<= 10000); replica i draws from
        ``SeedSequence(seed).spawn(replicas)[i]``.
    seed : int
        Root seed (non-negative).
    workers : int or None
        Threads running replicas in parallel (None: all cores this process may use).
        Results do not depend on it.
    rate : {"exact", "frozen"}
        "exact": Lewis-Shedler thinning of the time-dependent collision rate (default).
        "frozen": the paper's approximation (waiting time from the rate at the start of
        the flight); its error depends on the density. Contact operator only.
    operator : {"contact", "encounter"}
        "contact" (default): the paper's Boltzmann equation, one contact with a fresh point
        per collision. "encounter": its exact dilute limit, every contact of the two-body
        encounter with a point entering the needle's disk (:mod:`needlebath.dsmc.encounter`);
        returns an :class:`EncounterResult`.
    histograms : bool
        Also sample v.u_perp, v.u and omega at uniform grid times (costs ~10 %).
    progress : callable or None
        Called with the fraction done (0..1, burn-in included) from the calling thread.
    start : (gamma_T0, gamma_R0) or None
        Temperatures of the initial Maxwellian (default: the Gaussian theory's stationary
        ones, :func:`burn_in_plan`).
    burn_in : float or None
        Simulated time discarded at the start of each replica, in units of L sqrt(M/T);
        averaging starts exactly there. None (default): :func:`burn_in_plan` (10 slowest
        relaxation times of the linearised Gaussian energy balance or rotation times,
        at least 1000 collisions). Burn-ins estimated above 1e9 collisions per replica
        are refused with an InputError naming the reason.
    collapse_speed : float or None
        Encounter operator, ``collapse="hops"`` only: v_c of the hop regularisation, units
        of sqrt(T/M) (> 0 when alpha < 1; None: ``explicit_md.DEFAULT_COLLAPSE_SPEED``, the
        MD's default).
    contact_budget : int or None
        Encounter operator only: contacts allowed in one encounter (None:
        ``encounter.DEFAULT_CONTACT_BUDGET``); an encounter that reaches it is ended there
        and counted in ``capped_encounters``.
    collapse : {"slide", "hops"} or None
        Encounter operator only: how a sustained contact is followed. "slide": the exact
        frictionless sliding phase (``needlebath._contact``, "Sliding phase"). "hops":
        the MD's regularisation, elastic hops at the floor v_c. None (default): "hops"
        when ``collapse_speed`` is given, else "slide".
    snap_speed : float or None
        Encounter operator, ``collapse="slide"`` only: v_s, units of sqrt(T/M): a contact
        leaving the pair separating at alpha g_in <= v_s (0 < alpha < 1) is snapped to
        zero separation (None: ``needlebath._contact.DEFAULT_SNAP_SPEED``; > 0 when
        0 < alpha < 1).

    Returns
    -------
    DSMCResult or EncounterResult
        Error bars: replica standard errors with >= 10 replicas; with fewer, the larger
        of those and the pooled blocking errors (``error_bars``; ``warnings`` when the two
        differ by more than 2x).
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, progress, operator)
    model, vc, vs, budget = _encounter_options(scene, operator, collapse_speed, contact_budget, collapse,
                                               snap_speed)
    if replicas > MAX_RUN_REPLICAS:
        raise InputError(f"replicas must be <= {MAX_RUN_REPLICAS} for run (each keeps its blocking "
                         f"accumulator), got {replicas}; use more collisions per replica instead")
    collisions = _count("collisions", collisions, replicas, MAX_COLLISIONS)
    if not isinstance(histograms, (bool, np.bool_)):
        raise InputError(f"histograms must be True or False, got {histograms!r}")

    time_unit = math.sqrt(K.M / scene.temperature) * K.L  # L sqrt(M/T) in absolute units
    plan = burn_in_plan(scene, operator)
    if start is None:
        g0 = tuple(float(x) for x in plan["start"])
        start_rule = "stationary Gaussian theory" if plan["start"] != (1.0, 1.0) else "bath temperature"
    else:
        if isinstance(start, (str, bytes)) or not hasattr(start, "__len__") or len(start) != 2:
            raise InputError(f"start must be a pair (gamma_T0, gamma_R0), got {start!r}")
        g0 = tuple(check_gamma(f"start gamma_{w}", x) for w, x in zip("TR", start))
        start_rule = "given"
    tau_relax = plan["relaxation_time"]
    if burn_in is None:
        burn_time = plan["time"]
        rule = (f"{BURN_IN_RELAXATION_TIMES:g} x max(slowest decay time of the linearised Gaussian "
                f"energy balance, sqrt(I/(gamma_R T))), at least {MIN_BURN_IN_COLLISIONS} collisions, "
                "per replica") if operator == "contact" else (
                f"{BURN_IN_RELAXATION_TIMES:g} x the slowest decay time of the linearised Gaussian energy "
                f"balance (contact theory), at least {MIN_BURN_IN_COLLISIONS} collisions, per replica")
    else:
        burn_time = time_unit * check_number("burn_in", burn_in, low=0.0, low_open=False, unit="L sqrt(M/T)")
        rule = "given"
    burn_expected = _check_feasible(scene, plan, burn_time, operator)
    scales = time_scales(scene, *plan["start"])
    compile_seconds = _warm(rate, operator=operator)
    h = (BIN_FREE_TIMES_HISTOGRAMS if histograms else BIN_FREE_TIMES) / scales["collision_frequency"]
    params = _params(scene, rate, h, histograms, operator, vc, budget, model, vs)
    frozen = _frozen_arg(rate)
    states = seed_states(seed, replicas)
    per = [collisions // replicas + (1 if i < collisions % replicas else 0) for i in range(replicas)]
    if histograms and per[-1] < 100:
        raise InputError(f"histograms need at least 100 collisions per replica, got {per[-1]} "
                         f"({collisions} collisions over {replicas} replicas)")
    done = [0] * replicas
    stop = threading.Event()
    burn_each = int(math.ceil(burn_expected))
    total = collisions + replicas * burn_each
    sequential = workers == 1 or replicas == 1
    tick = (lambda: progress(sum(done) / total)) if (progress is not None and sequential) else None

    def task(i):
        return _run_replica(_private(states[i]), scene, params, frozen, per[i], burn_time, burn_each, g0,
                            done, i, stop, tick, operator)

    t0 = _time.perf_counter()
    outs = _map_threads(task, list(range(replicas)), workers, progress, total, done, stop)
    wall = _time.perf_counter() - t0
    if progress is not None:
        progress(1.0)

    acc = np.array([o[0][0] for o in outs])          # (R, ACC_SIZE), energies in units of T
    counts = np.array([o[0][1] for o in outs])       # (R, COUNT_SIZE)
    t_run = acc[:, K.A_TIME]
    g_t = acc[:, K.A_ET] / t_run
    g_r = 2.0 * acc[:, K.A_ER] / t_run
    by_replicas = {"gamma_T": replica_estimate(g_t, t_run), "gamma_R": replica_estimate(g_r, t_run)}

    total_time = float(t_run.sum())
    rate_coll = collisions / total_time
    auto = {}
    for q, (name, col, col2, scale) in enumerate((("gamma_T", K.A_ET, K.A_ET2, 1.0),
                                                 ("gamma_R", K.A_ER, K.A_ER2, 2.0))):
        taus, vars_, weights, conv, dof = [], [], [], True, 0
        for r, o in enumerate(outs):
            levels = blocking_from_levels(o[0][2][q])
            vom, level, ok = blocking_plateau(levels)
            conv &= ok
            mean = acc[r, col] / t_run[r]
            point_var = acc[r, col2] / t_run[r] - mean ** 2  # time-weighted <E^2> - <E>^2
            if math.isfinite(vom) and point_var > 0:
                # Var(time average) = 2 tau Var(E) / T_run  ->  tau
                taus.append(t_run[r] * vom / (2.0 * point_var))
                vars_.append(vom * scale * scale)
                weights.append(t_run[r])
                dof += int(levels["n_blocks"][level]) - 1
        if taus:
            w = np.array(weights) / np.sum(weights)
            tau = float(np.sum(w * np.array(taus)))
            # blocking error of the time-weighted mean over the replicas
            err_b = math.sqrt(float(np.sum(w * w * np.array(vars_))))
        else:
            tau = err_b = math.nan
        auto[name] = AutocorrelationTime(time=tau / time_unit, collisions=tau * rate_coll,
                                         independent_samples=total_time / (2.0 * tau) if tau > 0 else math.nan,
                                         error_blocking=err_b, converged=bool(conv), degrees_of_freedom=dof)
    estimates, error_bars, warnings = {}, {}, []
    for name in ("gamma_T", "gamma_R"):
        est, info, warn = _error_bar(name, by_replicas[name], auto[name], replicas)
        estimates[name] = est
        error_bars[name] = info
        warnings.extend(warn)

    nu = replica_estimate(counts[:, K.C_COLL] / t_run * time_unit, t_run)
    burn_collisions = [o[1] for o in outs]
    burn_info = {"time": burn_time / time_unit, "collisions": float(np.mean(burn_collisions)),
                 "total_collisions": int(np.sum(burn_collisions)),
                 "expected_collisions": float(burn_expected),
                 "relaxation_time": tau_relax / time_unit,
                 "rule": rule, "relaxation_time_source": plan["source"],
                 "start": list(g0), "start_rule": start_rule}
    hist = _histograms(scene, outs, counts) if histograms else None
    candidates = int(counts[:, K.C_CAND].sum())
    cost = Cost(collisions=int(counts[:, K.C_COLL].sum()), candidates=candidates, wall_seconds=wall,
                compile_seconds=compile_seconds, cpu_seconds=float(sum(o[2] for o in outs)))
    fields = dict(scene=scene, gamma_T=estimates["gamma_T"], gamma_R=estimates["gamma_R"], cost=cost,
                  autocorrelation_time=auto, burn_in=burn_info, histograms=hist,
                  replicas=replicas, rate=rate, workers=workers,
                  replica_gamma_T=g_t, replica_gamma_R=g_r, collision_frequency=nu,
                  error_bars=error_bars, operator=operator)
    if operator == "contact":
        prov = Provenance.of("dsmc", seed, rate=rate, replicas=replicas, collisions=collisions,
                             burn_in=burn_info["time"], start=list(g0), operator=operator)
        return DSMCResult(provenance=prov, warnings=tuple(warnings), **fields)
    prov = Provenance.of("dsmc", seed, rate=rate, replicas=replicas, collisions=collisions,
                         burn_in=burn_info["time"], start=list(g0), operator=operator,
                         collapse=model, collapse_speed=vc, snap_speed=vs, contact_budget=budget)
    enc = _encounter_fields(scene, outs, t_run, time_unit, budget, warnings, model)
    return EncounterResult(provenance=prov, warnings=tuple(warnings), collapse=model, collapse_speed=vc,
                           snap_speed=vs, contact_budget=budget, **enc, **fields)


def _encounter_options(scene, operator, collapse_speed, contact_budget, collapse=None, snap_speed=None):
    """(collapse model, v_c, v_s, contact budget) of the encounter operator; refuses them
    with the contact one, and each speed with the other model."""
    if operator != "encounter":
        for name, value in (("collapse_speed", collapse_speed), ("contact_budget", contact_budget),
                            ("collapse", collapse), ("snap_speed", snap_speed)):
            if value is not None:
                raise InputError(f"{name} applies to operator='encounter' only (the contact operator has "
                                 "one contact per collision)")
        return "hops", 0.0, 0.0, 0
    if collapse is None:
        collapse = "hops" if collapse_speed is not None else "slide"
    if collapse not in E.COLLAPSE_MODELS:
        raise InputError(f"collapse must be one of {tuple(E.COLLAPSE_MODELS)}, got {collapse!r}")
    budget = E.DEFAULT_CONTACT_BUDGET if contact_budget is None else \
        _count("contact_budget", contact_budget, 1, MAX_CONTACT_BUDGET)
    if collapse == "slide":
        if collapse_speed is not None:
            raise InputError("collapse_speed is the hop floor of collapse='hops'; collapse='slide' takes "
                             "snap_speed")
        if snap_speed is None:
            from needlebath._contact import DEFAULT_SNAP_SPEED
            snap_speed = DEFAULT_SNAP_SPEED
        vs = check_number("snap_speed", snap_speed, low=0.0, high=1.0, low_open=False)
        if vs == 0.0 and 0.0 < scene.alpha < 1.0:
            raise InputError("snap_speed must be > 0 when 0 < restitution < 1: without it a collapsing "
                             "bounce sequence has infinitely many contacts")
        return collapse, 0.0, vs, budget
    if snap_speed is not None:
        raise InputError("snap_speed belongs to collapse='slide'; collapse='hops' takes collapse_speed")
    if collapse_speed is None:
        from needlebath.explicit_md import DEFAULT_COLLAPSE_SPEED  # lazy: explicit_md imports this module
        collapse_speed = DEFAULT_COLLAPSE_SPEED
    vc = check_number("collapse_speed", collapse_speed, low=0.0, high=1.0, low_open=False)
    if vc == 0.0 and scene.alpha < 1.0:
        raise InputError("collapse_speed must be > 0 when restitution < 1: without it an inelastic "
                         "collapse has infinitely many contacts")
    return collapse, vc, 0.0, budget


def _encounter_fields(scene, outs, t_run, time_unit, budget, warnings, collapse="hops"):
    """The encounter counters of :class:`EncounterResult`, pooled over replicas (appends a
    warning when encounters were capped)."""
    tal = np.array([o[0][5] for o in outs])  # (R, TALLY_SIZE)
    hit = tal[:, E.X_HIT]
    entries = tal[:, E.X_ENTRIES]
    coll = tal[:, E.X_COLL]

    def ratio(num, den):
        with np.errstate(divide="ignore", invalid="ignore"):
            return replica_estimate(num / den, den) if den.sum() > 0 else Estimate(math.nan, math.nan)

    capped = int(tal[:, E.X_CAPPED].sum())
    if capped:
        warnings.append(f"{capped} of {int(entries.sum())} encounters reached the contact budget of {budget} "
                        "contacts and were ended there (capped_encounters)")
    with np.errstate(divide="ignore", invalid="ignore"):
        overlap = scene.density * t_run / tal[:, E.X_DURATION]
    return {
        "encounters": int(entries.sum()),
        "contacts_per_encounter": ratio(tal[:, E.X_CONTACTS], hit),
        "contacts_per_entry": ratio(tal[:, E.X_CONTACTS], entries),
        "recollision_fraction": ratio(tal[:, E.X_RECOLL], coll),
        "hops_per_collision": ratio(tal[:, E.X_HOPS], coll),
        "slides_per_collision": ratio(tal[:, E.X_SLIDES], coll),
        "miss_fraction": ratio(entries - hit, entries),
        "encounter_time": ratio(tal[:, E.X_DURATION] / time_unit, entries),
        "overlap_density": replica_estimate(overlap, tal[:, E.X_DURATION]),
        "capped_encounters": capped,
        "diagnostics": {
            "suspended_searches": int(tal[:, E.X_RESCAN].sum()),
            "not_approaching_contacts": int(tal[:, E.X_NOTAPP].sum()),
            "anomalies": int(tal[:, E.X_ANOM].sum()),
            "encounter_time_hit": float(tal[:, E.X_DURATION_HIT].sum() / time_unit / max(hit.sum(), 1.0)),
            "burn_in_capped_encounters": int(sum(o[3] for o in outs)),
            "simulated_time": float(t_run.sum() / time_unit),
            **({"slides": int(tal[:, E.X_SLIDES].sum()), "tip_exits": int(tal[:, E.X_TIP_EXITS].sum()),
                "lift_offs": int(tal[:, E.X_LIFT_OFFS].sum()), "releases": int(tal[:, E.X_RELEASES].sum()),
                "slide_time": float(tal[:, E.X_SLIDE_TIME].sum() / time_unit / max(tal[:, E.X_SLIDES].sum(), 1.0))}
               if collapse == "slide" else {}),
        },
    }


def _error_bar(name, rep, auto, replicas):
    """The reported error bar of one quantity (:func:`choose_error_bar` with the replica
    estimate ``rep`` and the blocking analysis ``auto``)."""
    return choose_error_bar(name, rep.value, rep.error, auto.error_blocking, auto.degrees_of_freedom,
                            auto.converged, replicas)


def choose_error_bar(name, value, err_r, err_b, dof_b, converged, replicas):
    """The reported error bar of one quantity, which estimate it is, and warnings; the one
    rule of the DSMC and the MD.

    R >= FEW_REPLICAS: the replica standard error ``err_r`` (R - 1 degrees of freedom).
    R = 1: the pooled blocking error ``err_b`` (``dof_b`` degrees of freedom; NaN when the
    blocking found none). 1 < R < FEW_REPLICAS: the larger of the two (the replica error
    with R - 1 <= 8 degrees of freedom is itself uncertain by ~1/sqrt(2 (R - 1)), 35 % at
    R = 4, and under-covers; the blocking error pools many blocks).

    Returns
    -------
    (Estimate(value, error), info, warnings)
        ``info``: method, degrees_of_freedom, replica_error, blocking_error, their ratio and
        whether the blocking converged.
    """
    finite_b = math.isfinite(err_b) and err_b > 0
    if (replicas == 1 and finite_b) or (replicas < FEW_REPLICAS and finite_b and err_b > err_r):
        method, err, dof = "blocking", err_b, dof_b
    elif replicas == 1:
        method, err, dof = "blocking", math.nan, 0
    else:
        method, err, dof = "replicas", err_r, replicas - 1
    ratio = err_r / err_b if (finite_b and math.isfinite(err_r)) else math.nan
    warnings = []
    if math.isfinite(ratio) and ratio > 0 and not 1.0 / ERROR_DISAGREEMENT <= ratio <= ERROR_DISAGREEMENT:
        warnings.append(f"{name}: replica and blocking errors differ by a factor {max(ratio, 1 / ratio):.2g} "
                        f"({err_r:.3g} vs {err_b:.3g}): the run may be too short for its correlation time")
    if method == "blocking" and not converged:
        warnings.append(f"{name}: the blocking analysis found no plateau: the error bar is a lower bound")
    info = {"method": method, "degrees_of_freedom": int(dof), "replica_error": err_r,
            "blocking_error": err_b, "ratio": ratio, "converged": bool(converged)}
    return Estimate(value, float(err)), info, warnings


def check_gamma(name, x):
    return check_number(name, x, low=0.0, high=1e6)


def _histograms(scene, outs, counts):
    """Normalised histograms of the state sampled at the uniform grid times.

    ``density`` is counts / (all samples x bin width), so it integrates to the fraction of
    samples inside the edges (+-6 sqrt(T/M) for velocities, +-6 sqrt(T/I) for omega; 1 to
    within ~1e-8 unless the distribution has fat tails). Moments are from all samples, not
    from the bins, about zero (each component has mean zero by symmetry): variance <x^2>,
    excess kurtosis <x^4>/<x^2>^2 - 3. Error bars from the spread of the replicas.
    """
    names = ("v_normal", "v_axial", "omega")
    spans = (HIST_SPAN * math.sqrt(scene.temperature / K.M),) * 2 + \
            (HIST_SPAN * math.sqrt(scene.temperature / scene.inertia),)
    nsamp = np.maximum(counts[:, K.C_SAMPLES].astype(float), 1.0)  # >= 1 (checked by run)
    out = {}
    for q, (name, span) in enumerate(zip(names, spans)):
        edges = np.linspace(-span, span, HIST_BINS + 1)
        width = edges[1] - edges[0]
        c = np.array([o[0][3][q] for o in outs], dtype=float)      # (R, nbins)
        mom = np.array([o[0][4][q] for o in outs])                   # (R, 2): sum x^2, x^4
        dens_r = c / (nsamp[:, None] * width)
        dens = c.sum(0) / (nsamp.sum() * width)
        m2_r = mom[:, K.H_X2] / nsamp
        m4_r = mom[:, K.H_X4] / nsamp
        kurt_r = m4_r / m2_r ** 2 - 3.0
        if len(outs) > 1:
            err = dens_r.std(0, ddof=1) / math.sqrt(len(outs))
            var = replica_estimate(m2_r, nsamp)
            kurt_err = replica_estimate(kurt_r, nsamp).error
        else:  # Poisson counting error (ignores correlation between grid samples)
            err = np.sqrt(c[0]) / (nsamp[0] * width)
            var = Estimate(float(m2_r[0]), math.nan)
            kurt_err = math.nan
        m2 = mom[:, K.H_X2].sum() / nsamp.sum()
        m4 = mom[:, K.H_X4].sum() / nsamp.sum()
        out[name] = Histogram(edges=edges, density=dens, error=err,
                              variance=Estimate(float(m2), var.error),
                              excess_kurtosis=Estimate(float(m4 / m2 ** 2 - 3.0), float(kurt_err)))
    return out


# --- relaxation ----------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class DSMCRelaxation(EnsembleRelaxation):
    """A :class:`needlebath.result.EnsembleRelaxation` (``times``, ``gamma_T``, ``gamma_R``,
    their errors, scene, replicas, cost, provenance) with the DSMC's rate and operator."""

    rate: str = "exact"
    operator: str = "contact"
    provenance: Provenance = Provenance.of("dsmc")

    def to_dict(self) -> dict:
        """JSON record: the arrays, scene, seed, version, cost, parameters and operator."""
        return {**super().to_dict(), "operator": self.operator}


#: Replicas per relax task (the unit of work of a thread, and of the ensemble sums).
RELAX_BATCH = 64


def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times, *, replicas: int = 1000,
          seed: int = 0, workers: int | None = 1, rate: str = "exact",
          operator: str = "contact", collapse_speed: float | None = None,
          contact_budget: int | None = None, collapse: str | None = None,
          snap_speed: float | None = None) -> DSMCRelaxation:
    """Ensemble relaxation gamma_T(t), gamma_R(t) from Maxwellians at (gamma_T0, gamma_R0).

    Parameters
    ----------
    scene : Scene
    gamma_T0, gamma_R0 : float
        Initial temperature ratios (the needle starts from the Maxwellian at them).
    times : array_like
        Non-decreasing times >= 0 in units of L sqrt(M/T) (as ``theory.relax``).
    replicas : int
        Ensemble size; replica i draws from ``SeedSequence(seed).spawn(replicas)[i]``.
    seed, workers, rate, operator, collapse_speed, contact_budget, collapse, snap_speed
        As in :func:`run` (with ``operator="encounter"`` the ensemble follows the dilute
        limit; ``cost.collisions`` then counts encounters with a contact).

    Returns
    -------
    DSMCRelaxation
        A needlebath.result.EnsembleRelaxation: ensemble means of M v^2/(2T) and I omega^2/T at
        ``times`` with standard errors (std over replicas / sqrt(replicas); NaN for one
        replica), plus ``cost`` and ``provenance`` (seed, version, parameters). Memory is
        O(workers x len(times)): the ensemble is summed batch by batch, in batch order
        (so the numbers do not depend on ``workers``).
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, None, operator)
    model, vc, vs, budget = _encounter_options(scene, operator, collapse_speed, contact_budget, collapse,
                                               snap_speed)
    g0 = (check_gamma("gamma_T0", gamma_T0), check_gamma("gamma_R0", gamma_R0))
    t = check_times(times)
    time_unit = math.sqrt(K.M / scene.temperature) * K.L
    t_abs = t * time_unit
    nu = time_scales(scene, max(g0[0], 1.0), max(g0[1], 1.0))["collision_frequency"]
    expected = replicas * t_abs[-1] * nu
    if expected > MAX_COLLISIONS:
        raise InputError(f"relax would need about {expected:.2g} collisions (replicas x collision "
                         f"frequency x last time), more than {MAX_COLLISIONS:.0e}")
    if t_abs[-1] > 0 and operator == "contact":
        sc = time_scales(scene, *g0)
        turn = 1.0 / (sc["rotation_time"] * nu) if g0[1] > 0 else 0.0
        if not turn <= MAX_TURN_PER_FLIGHT:
            raise InputError(f"density n L^2 = {scene.density:.3g} is too small: the needle turns ~{turn:.2g} "
                             "rad between collisions, so its orientation at a collision is lost to rounding")
    compile_seconds = _warm(rate, relax=True, operator=operator)
    params = _params(scene, rate, 1.0, False, operator, vc, budget, model, vs)
    frozen = _frozen_arg(rate)
    states = seed_states(seed, replicas)
    batches = [range(a, min(a + RELAX_BATCH, replicas)) for a in range(0, replicas, RELAX_BATCH)]
    stop = threading.Event()

    def task(b):
        sums = np.zeros((4, t.size))
        coll = cand = 0
        for i in batches[b]:
            if stop.is_set():
                raise _Stopped
            rng = _private(states[i])
            st = _initial_state(rng, scene, *g0)
            if operator == "encounter":
                c, nc = E.relax_replica(st, rng, params, t_abs, sums[0], sums[1], sums[2], sums[3],
                                        E.new_tally())
            else:
                c, nc = K.relax_replica(st, rng, params, t_abs, sums[0], sums[1], sums[2], sums[3], frozen)
            if c < 0:
                raise KernelError(f"DSMC relax stopped in replica {i}: a free flight could not be drawn "
                                  f"(non-finite state or runaway thinning) for n L^2 = {scene.density:.3g}, "
                                  f"m/M = {scene.mass_ratio:.3g}, I/(ML^2) = {scene.inertia:.3g}")
            coll += c
            cand += nc
        return sums, coll, cand

    total = np.zeros((4, t.size))
    coll = cand = 0
    t0, c0 = _time.perf_counter(), _time.process_time()
    # a bounded window of batches in flight; results merged in batch order (determinism)
    window = 2 * workers
    if workers == 1:
        for b in range(len(batches)):
            sums, c, nc = task(b)
            total += sums
            coll += c
            cand += nc
    else:
        pool = ThreadPoolExecutor(max_workers=workers)
        try:
            futures = {}
            nxt = 0
            for b in range(len(batches)):
                while nxt < len(batches) and nxt < b + window:
                    futures[nxt] = pool.submit(task, nxt)
                    nxt += 1
                sums, c, nc = futures.pop(b).result()
                total += sums
                coll += c
                cand += nc
        except BaseException:
            stop.set()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    wall = _time.perf_counter() - t0
    mean_t = total[0] / replicas
    mean_r = total[2] / replicas
    if replicas > 1:
        # Var = (sum x^2 - R mean^2)/(R - 1); x = E/T is O(1), so no cancellation problem
        var_t = np.maximum(total[1] - replicas * mean_t ** 2, 0.0) / (replicas - 1)
        var_r = np.maximum(total[3] - replicas * mean_r ** 2, 0.0) / (replicas - 1)
        et, er = np.sqrt(var_t / replicas), 2.0 * np.sqrt(var_r / replicas)
    else:
        et = er = np.full(t.size, np.nan)
    cost = Cost(collisions=int(coll), candidates=int(cand), wall_seconds=wall,
                compile_seconds=compile_seconds, cpu_seconds=_time.process_time() - c0)
    extra = {} if operator == "contact" else {"collapse": model, "collapse_speed": vc, "snap_speed": vs,
                                              "contact_budget": budget}
    prov = Provenance.of("dsmc", seed, task="relax", rate=rate, replicas=replicas,
                         gamma_T0=g0[0], gamma_R0=g0[1], operator=operator, **extra)
    return DSMCRelaxation(times=t, gamma_T=mean_t, gamma_R=2.0 * mean_r, gamma_T_err=et, gamma_R_err=er,
                          scene=scene, replicas=replicas, rate=rate, operator=operator, cost=cost,
                          provenance=prov)
