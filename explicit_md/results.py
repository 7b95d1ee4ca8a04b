"""The MD's result types: :class:`MDResult` and the bath profile around the needle."""

from __future__ import annotations

import dataclasses

import numpy as np

from needlebath.result import Cost, Estimate, Provenance, record
from needlebath.scene import Scene

__all__ = ["MDResult", "BathProfile"]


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
class MDResult:
    """Result of :func:`run` (time averages over all replicas after burn-in)."""

    scene: Scene
    gamma_T: Estimate
    """Translational temperature ratio M <v^2>/(2T) (2 degrees of freedom)."""
    gamma_R: Estimate
    """Rotational temperature ratio I <omega^2>/T."""
    cost: Cost
    provenance: Provenance
    box: float
    """Window side in units of L."""
    walls: str
    """``thermal`` or ``specular``."""
    far_bath: str
    """``implicit`` (only the points near the needle are simulated) or ``explicit``."""
    collapse_speed: float
    """Regularisation speed v_c of inelastic collapse (units of sqrt(T/M))."""
    burn_in: int
    """Needle collisions discarded per replica before averaging."""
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
    bath: BathProfile | None
    histograms: dict | None
    """``v_normal``, ``v_axial``, ``omega`` -> :class:`needlebath.result.Histogram`, or None."""
    reemitted: np.ndarray | None
    """Re-emitted (normal, tangential) velocities from the thermal walls, shape (k, 2)."""
    diagnostics: dict
    """Event counts per collision, re-plans, re-centrings, anomalies (all should be 0)."""
    replica_gamma_T: np.ndarray
    replica_gamma_R: np.ndarray
    error_bars: dict = dataclasses.field(default_factory=dict)
    """Per quantity (``gamma_T``, ``gamma_R``, ``gamma_normal``, ``gamma_axial``,
    ``recollision_fraction``, ``contact_time_fraction``, ``hops_per_collision``):
    ``method`` ("replicas" or "blocking": which error is reported), ``degrees_of_freedom``,
    ``replica_error``, ``blocking_error``, their ``ratio`` and ``converged`` (a blocking
    plateau was found in every replica)."""
    warnings: tuple = ()
    """Readable warnings about the error bars (disagreeing estimates, unconverged blocking)."""

    def to_dict(self) -> dict:
        bath = None
        if self.bath is not None:
            bath = {"radii": self.bath.radii, "density": self.bath.density,
                    "density_err": self.bath.density_err, "temperature": self.bath.temperature,
                    "temperature_err": self.bath.temperature_err}
        return record(
            self.scene, self.provenance, self.gamma_T, self.gamma_R, self.cost,
            box=self.box, walls=self.walls, far_bath=self.far_bath, burn_in=self.burn_in,
            collapse_speed=self.collapse_speed,
            recollision_fraction=self.recollision_fraction.value,
            recollision_fraction_err=self.recollision_fraction.error,
            contact_time_fraction=self.contact_time_fraction.value,
            contact_time_fraction_err=self.contact_time_fraction.error,
            hops_per_collision=self.hops_per_collision.value,
            gamma_normal=self.gamma_normal.value, gamma_normal_err=self.gamma_normal.error,
            gamma_axial=self.gamma_axial.value, gamma_axial_err=self.gamma_axial.error,
            bath=bath, diagnostics=self.diagnostics,
            histograms=self.histograms, error_bars=self.error_bars, warnings=list(self.warnings),
        )

