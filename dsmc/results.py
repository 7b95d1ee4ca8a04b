"""The DSMC's result types: stationary temperatures of either collision operator, their
autocorrelation times, and ensemble relaxations."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from needlebath.result import Cost, EnsembleRelaxation, Estimate, Provenance, SteadyResult
from needlebath.scene import Scene

__all__ = ["AutocorrelationTime", "DSMCResult", "EncounterResult", "DSMCRelaxation"]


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
class DSMCResult(SteadyResult):
    """Stationary temperature ratios of the needle from the DSMC.

    gamma_T = <M v^2>/(2T) and gamma_R = <I omega^2>/T are time averages (sum E dt / sum dt
    over free flights), pooled over independent replicas; their error bars are the standard
    errors of the replica means (weighted by each replica's simulated time), or, with fewer
    than 10 replicas, the larger of that and the pooled blocking error (``error_bars``
    says which, with its degrees of freedom).
    """

    scene: Scene
    """The scene simulated."""
    gamma_T: Estimate
    """gamma_T = <M v^2>/(2T), the translational temperature over the bath's."""
    gamma_R: Estimate
    """gamma_R = <I omega^2>/T, the rotational temperature over the bath's."""
    cost: Cost
    """Collisions (after burn-in, all replicas), encounters, hops and seconds."""
    provenance: Provenance
    """Method ``dsmc``, root seed, parameters and version."""
    autocorrelation_time: dict
    """``{"gamma_T": AutocorrelationTime, "gamma_R": AutocorrelationTime}``."""
    burn_in_time: float
    """Simulated time discarded at the start of each replica (mean over replicas), in units
    of L sqrt(M/T)."""
    burn_in_collisions: float
    """Collisions discarded at the start of each replica (mean over replicas; not in
    ``cost.collisions``)."""
    burn_in_plan: dict
    """How the burn-in was chosen: ``rule``, ``expected_collisions`` (the up-front estimate
    per replica), ``total_collisions`` (all replicas), ``relaxation_time`` and its
    ``relaxation_time_source``, the ``start`` gammas and ``start_rule``."""
    histograms: dict | None
    """``{"v_normal", "v_axial", "omega"}`` -> Histogram, or None."""
    replicas: int
    """Independent replicas pooled."""
    rate: str
    """Waiting times: ``exact`` (thinning) or ``frozen`` (the paper's rate at the start of
    each flight; contact operator only)."""
    workers: int
    """Worker processes that ran the replicas (the result does not depend on it)."""
    replica_gamma_T: np.ndarray
    """Per-replica time averages of gamma_T, shape (replicas,)."""
    replica_gamma_R: np.ndarray
    """Per-replica time averages of gamma_R, shape (replicas,)."""
    collision_frequency: Estimate
    """Collisions per unit time (L sqrt(M/T)) per needle: compare ``theory.collision_frequency``."""
    error_bars: dict = dataclasses.field(default_factory=dict)
    """Per quantity: ``method`` ("replicas" or "blocking": which error is reported),
    ``degrees_of_freedom`` of it, ``replica_error``, ``blocking_error`` and their ``ratio``."""
    warnings: tuple = ()
    """Readable warnings about the error bars (disagreeing estimates, unconverged blocking)."""
    operator: str = "contact"
    """Collision operator: ``contact`` (the paper's equation) or ``encounter`` (its dilute limit)."""

    record_omit = ("replica_gamma_T", "replica_gamma_R")


@dataclasses.dataclass(frozen=True)
class EncounterResult(DSMCResult):
    """A :class:`DSMCResult` of the encounter operator (``operator="encounter"``), the exact
    dilute limit of the explicit bath (:mod:`needlebath.dsmc.encounter`).

    An *encounter* is the entry of a fresh point into the disk of radius L/2 around the
    needle centre, followed to its exit; ``cost.collisions`` (the ``collisions`` argument
    of :func:`run`) counts its contacts that are not hops, ``cost.encounters`` the
    entries with at least one contact. Per-replica ratios are pooled with
    :func:`needlebath.stats.replica_estimate` (error bar: the replica standard
    error; NaN with one replica). The contact counters follow the MD's definitions
    (``explicit_md._events.collide``): a *hop* is a contact raised to v_c that arrived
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
    contact_budget: int = 0
    """Contacts allowed in one encounter."""
    arrivals: dict | None = None
    """The fed rung's arrivals (``flux``, ``fresh_temperature``, ``returning_temperature``,
    ``returning_fraction``: :class:`needlebath.dsmc.arrivals.Arrivals`), or None for the
    equilibrium bath (the plain encounter limit)."""
    entries: int = 0
    """Entries of points into the disk (after burn-in, all replicas), with or without a
    contact (``cost.encounters`` counts those with a contact)."""
    contacts_per_encounter: Estimate = Estimate(math.nan, math.nan)
    """Contacts (hops included) per encounter with at least one contact (per collision)."""
    contacts_per_entry: Estimate = Estimate(math.nan, math.nan)
    """Contacts (hops included) per entry."""
    recollision_fraction: Estimate = Estimate(math.nan, math.nan)
    """Recollisions / collisions, hops excluded from both (the MD's ``recollision_fraction``)."""
    hops_per_collision: Estimate = Estimate(math.nan, math.nan)
    """Hops of sustained contacts / collisions (the MD's ``hops_per_collision``)."""
    slides_per_collision: Estimate = Estimate(math.nan, math.nan)
    """Sliding phases / collisions (0 with ``collapse="hops"``)."""
    miss_fraction: Estimate = Estimate(math.nan, math.nan)
    """Fraction of the entries with no contact."""
    encounter_time: Estimate = Estimate(math.nan, math.nan)
    """Mean duration tau_e of an encounter (entry to exit of the disk, over all entries), in
    L sqrt(M/T). It takes no time on the operator's clock."""
    overlap_density: Estimate = Estimate(math.nan, math.nan)
    """n* L^2 = 1 / (c tau_e), where c = entries per unit time per unit density (c =
    L E|u - v| averaged over the stationary state): by Little's law the disk holds on
    average n c tau_e points in encounter, one at n = n*. Independent of the scene's n;
    the dilute limit needs n << n* (docs/physics.md, "The dilute limit is an encounter operator": encounters overlap when n L E|u - v| tau_e
    is no longer small). Pooled over replicas: n sum(T_run) / sum(encounter durations)
    (the replicas' ratios weighted by their summed durations), its error from the
    replicas' spread."""
    capped_encounters: int = 0
    """Encounters ended at the contact budget (all replicas, burn-in excluded)."""
    arrival_flux: Estimate = Estimate(math.nan, math.nan)
    """The rung's own arrival measures, by the MD's estimators
    (:mod:`needlebath.arrival_measures`): entries over the equilibrium bath's entries into
    the disk moving at the needle's velocity (1 for the plain limit; the fed rung's
    ``arrivals["flux"]``)."""
    arrival_temperature: Estimate = Estimate(math.nan, math.nan)
    """Mean kinetic energy of the entries over the equilibrium bath's entries' at the
    needle's velocities."""
    arrival_temperature_fresh: Estimate = Estimate(math.nan, math.nan)
    """The same for the fresh process's entries (the fed rung's target
    ``arrivals["fresh_temperature"]``)."""
    arrival_temperature_returning: Estimate = Estimate(math.nan, math.nan)
    """The same for the returning process's entries (NaN without them)."""
    returning_fraction: Estimate = Estimate(math.nan, math.nan)
    """Share of the entries by the returning process (0 for the plain limit)."""
    arrival_processes: dict | None = None
    """The fed rung's two fluxes, solved so that its own measures equal ``arrivals``
    (:class:`needlebath.dsmc.arrivals.ArrivalProcesses`: ``fresh_density`` n_f/n,
    ``fresh_temperature`` T_f/T, ``returning_density``, ``returning_temperature``); None for
    the plain limit."""
    diagnostics: dict = dataclasses.field(default_factory=dict)
    """``suspended_searches`` (first-contact searches resumed after MAXIT steps),
    ``not_approaching_contacts``, ``anomalies`` (contacts off the segment: 0),
    ``encounter_time_hit`` (mean duration of the encounters with a contact, L sqrt(M/T)),
    ``burn_in_capped_encounters``, ``simulated_time`` (production time summed over the
    replicas, L sqrt(M/T)), ``pilot_collisions`` (the fed rung's pilot run, 0 without one); with ``collapse="slide"`` also ``slides``, ``tip_exits`` and
    ``lift_offs`` (how the slides ended), ``releases`` (contacts left at zero normal
    velocity with the face not pushing) and ``slide_time`` (mean duration of a slide,
    L sqrt(M/T))."""


@dataclasses.dataclass(frozen=True)
class DSMCRelaxation(EnsembleRelaxation):
    """A :class:`needlebath.result.EnsembleRelaxation` (``times``, ``gamma_T``, ``gamma_R``,
    their errors, scene, replicas, cost, provenance) with the DSMC's rate and operator."""

    rate: str = "exact"
    """Waiting times: ``exact`` (thinning) or ``frozen`` (the paper's rate at the start of
    each flight)."""
    operator: str = "contact"
    """Collision operator: ``contact`` (the paper's equation) or ``encounter`` (its dilute limit)."""
    provenance: Provenance = Provenance.of("dsmc")
