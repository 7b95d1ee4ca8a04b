"""The MD's result types: :class:`MDResult` and the bath profile around the needle."""

from __future__ import annotations

import dataclasses

import numpy as np

from needlebath.result import Cost, Estimate, Provenance, SteadyResult
from needlebath.scene import Scene

__all__ = ["MDResult", "BathProfile", "ARRIVAL_MEASURES"]

#: The MD's arrival measures: what the needle meets, against the equilibrium flux at its
#: own velocity (fields of :class:`MDResult`).
ARRIVAL_MEASURES = ("arrival_flux", "arrival_temperature", "arrival_temperature_fresh",
                    "arrival_temperature_returning", "returning_fraction", "overlap_fraction")


@dataclasses.dataclass(frozen=True)
class BathProfile:
    """Bath density and temperature against distance from the needle centre (time averages)."""

    radii: np.ndarray
    """Bin centres, shape (nbins,), units of L."""
    density: np.ndarray
    """Number density n(r) / n (1 far from the needle), shape (nbins,)."""
    density_err: np.ndarray
    """Standard error over replicas, shape (nbins,)."""
    temperature: np.ndarray
    """Kinetic temperature m <v^2>/2 of the points in each bin over T, shape (nbins,)."""
    temperature_err: np.ndarray
    """Standard error over replicas, shape (nbins,)."""
    box_x: np.ndarray
    """Centres of slabs across the window (x in units of L), shape (nslabs,)."""
    box_density: np.ndarray
    """Density of each slab over n (uniform: 1), shape (nslabs,)."""
    box_density_err: np.ndarray
    """Standard error over replicas."""
    box_temperature: np.ndarray
    """Kinetic temperature of each slab over T."""
    box_temperature_err: np.ndarray
    """Standard error over replicas."""


@dataclasses.dataclass(frozen=True)
class MDResult(SteadyResult):
    """Result of :func:`run` (time averages over all replicas after burn-in)."""

    scene: Scene
    """The scene simulated."""
    gamma_T: Estimate
    """Translational temperature ratio M <v^2>/(2T) (2 degrees of freedom)."""
    gamma_R: Estimate
    """Rotational temperature ratio I <omega^2>/T."""
    cost: Cost
    """Collisions, encounters, hops, events and seconds (wall, CPU, compilation)."""
    provenance: Provenance
    """Seed, version and the run's parameters."""
    box: float
    """Window side in units of L."""
    walls: str
    """``thermal`` or ``specular``."""
    far_bath: str
    """``implicit`` (only the points near the needle are simulated) or ``explicit``."""
    returns: bool
    """True: the MD; False: the overlap-only MD (every point forgotten when it leaves the
    needle's disk, fresh entries unchecked: no arrival is a returning one)."""
    collapse_speed: float
    """Regularisation speed v_c of inelastic collapse (units of sqrt(T/M))."""
    burn_in_time: float
    """Simulated time discarded per replica before averaging (mean over replicas), units
    of L sqrt(M/T)."""
    burn_in_collisions: float
    """Collisions discarded per replica before averaging (mean over replicas)."""
    recollision_fraction: Estimate
    """Fraction of collisions (hops excluded) with points that already hit the needle since
    their last wall contact: the bounces of a collapse sequence and two-body recollisions."""
    contact_time_fraction: Estimate
    """Fraction of time in sustained contact (a point hopping with normal speed <= v_c)."""
    hops_per_collision: Estimate
    """Regularised contacts (outgoing normal speed raised to v_c) per collision."""
    gamma_normal: Estimate
    """M <v_n^2>_t / T for the velocity component normal to the needle."""
    gamma_axial: Estimate
    """M <v_a^2>_t / T for the component along the needle."""
    collision_frequency: Estimate
    """Needle collisions (hops not counted) per unit time L sqrt(M/T), pooled over the
    replicas as the other ratios (the DSMC's ``collision_frequency``)."""
    arrival_flux: Estimate
    """Entries of bath points into the needle's disk (radius L/2 about its centre) per unit
    time over the equilibrium flux n L E abs(u - V) at the needle's instantaneous velocity V,
    time-averaged: entries / int n L E|u - V(t)| dt (1 in the dilute limit)."""
    arrival_temperature: Estimate
    """Mean kinetic energy m u^2/2 of the entering points over that of the equilibrium
    flux's entering points at the needle's velocity: (sum m u^2/2 / entries) /
    (int n L E[abs(u - V) m u^2/2] dt / int n L E abs(u - V) dt) (1 in the dilute limit)."""
    arrival_temperature_fresh: Estimate
    """The same for the fresh entries (points that have not touched the needle since their
    emission at the window wall)."""
    arrival_temperature_returning: Estimate
    """The same for the returning entries (points that have touched the needle before)."""
    returning_fraction: Estimate
    """Share of the entries made by points that have touched the needle before."""
    overlap_fraction: Estimate
    """Share of the encounters (passages of a point through the disk, entry to exit) during
    which another point was inside the disk."""
    bath: BathProfile | None
    """The bath around the needle and across the window, or None (``bath=False``)."""
    histograms: dict | None
    """``v_normal``, ``v_axial``, ``omega`` -> :class:`needlebath.result.Histogram`, or None."""
    reemitted: np.ndarray | None
    """Re-emitted (normal, tangential) velocities from the thermal walls, shape (k, 2)."""
    diagnostics: dict
    """Event counts per collision, re-plans, re-centrings, anomalies (all should be 0)."""
    replica_gamma_T: np.ndarray
    """gamma_T of each replica, shape (replicas,)."""
    replica_gamma_R: np.ndarray
    """gamma_R of each replica, shape (replicas,)."""
    error_bars: dict = dataclasses.field(default_factory=dict)
    """Per quantity (``gamma_T``, ``gamma_R``, ``gamma_normal``, ``gamma_axial``,
    ``recollision_fraction``, ``contact_time_fraction``, ``hops_per_collision``,
    ``collision_frequency`` and the
    :data:`ARRIVAL_MEASURES`; a ratio of ratios by its linearisation):
    ``method`` ("replicas" or "blocking": which error is reported), ``degrees_of_freedom``,
    ``replica_error``, ``blocking_error``, their ``ratio`` and ``converged`` (a blocking
    plateau was found in every replica)."""
    warnings: tuple = ()
    """Readable warnings about the error bars (disagreeing estimates, unconverged blocking)."""
    arrival_correlation: dict = dataclasses.field(default_factory=dict)
    """Correlation coefficients of the estimates of ``arrival_temperature_fresh``,
    ``arrival_temperature_returning`` and ``returning_fraction`` (keys ``"a:b"``,
    :func:`needlebath.arrival_measures.arrival_measures`): the fed rung's input error
    propagates them."""

    record_omit = ("reemitted", "replica_gamma_T", "replica_gamma_R")
