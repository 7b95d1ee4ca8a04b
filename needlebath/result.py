"""Value types shared by the methods' results: estimates, cost, provenance.

Every method's result is a frozen dataclass holding :class:`Estimate` values, a
:class:`Cost` and a :class:`Provenance`, and turns itself into one flat JSON record with
:func:`record`, so that `dsmc`, `md`, `sweep` and the validation report all speak the
same keys: ``gamma_T``, ``gamma_T_err``, ``gamma_R``, ``gamma_R_err``, ``collisions``,
``wall_seconds``, ``collisions_per_second``, ``scene``, ``seed``, ``version``, ...
"""

from __future__ import annotations

import dataclasses
import math
from importlib import metadata
from typing import Any, NamedTuple

import numpy as np

__all__ = ["Estimate", "Cost", "Provenance", "Histogram", "Relaxation", "EnsembleRelaxation", "VERSION",
           "record", "jsonable"]


def _version() -> str:
    try:
        return metadata.version("needlebath")
    except metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


#: Version string recorded in every result.
VERSION = _version()


class Estimate(NamedTuple):
    """A measured or computed quantity with its one-standard-error bar."""

    value: float
    """Best estimate."""
    error: float = 0.0
    """One standard error (0 for an exact theory value)."""

    def deviation(self, other: "Estimate") -> float:
        """Difference to ``other`` in units of the combined error bar (inf if both are 0)."""
        err = math.hypot(self.error, other.error)
        diff = self.value - other.value
        if err == 0.0:
            return 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
        return diff / err


class Histogram(NamedTuple):
    """A normalised, time-weighted distribution of one needle velocity component."""

    edges: np.ndarray
    """Bin edges, shape (nbins + 1,), of the variable itself in reduced units M = L = 1:
    velocities in L per time unit, omega in radians per time unit (time unit L sqrt(M/T)).
    The variance of omega is therefore gamma_R T / I, that of a velocity component
    gamma T / M."""
    density: np.ndarray
    """Probability density per bin, shape (nbins,), integrating to 1 over the edges' range."""
    error: np.ndarray
    """Standard error of ``density`` per bin, shape (nbins,) (from independent replicas)."""
    variance: Estimate
    """Measured variance of the variable in the units of ``edges`` (gamma_T T/M for a
    velocity component, gamma_R T/I for omega): the Gaussian to compare is N(0, variance)."""
    excess_kurtosis: Estimate
    """<x^4>/<x^2>^2 - 3 (0 for a Gaussian)."""


@dataclasses.dataclass(frozen=True)
class Relaxation:
    """gamma_T(t), gamma_R(t) on a time grid (time in units of L sqrt(M/T))."""

    times: np.ndarray
    """Times, shape (n,)."""
    gamma_T: np.ndarray
    """Translational temperature ratio at ``times``, shape (n,)."""
    gamma_R: np.ndarray
    """Rotational temperature ratio at ``times``, shape (n,)."""
    gamma_T_err: np.ndarray | None = None
    """Standard error of gamma_T (None for the deterministic theory)."""
    gamma_R_err: np.ndarray | None = None
    """Standard error of gamma_R (None for the deterministic theory)."""


@dataclasses.dataclass(frozen=True)
class Cost:
    """What a result cost to compute."""

    collisions: int = 0
    """Accepted needle-point collisions (all replicas, burn-in excluded)."""
    candidates: int = 0
    """Proposed events (thinning candidates in the DSMC, events of any kind in the MD)."""
    wall_seconds: float = 0.0
    """Wall-clock seconds of the simulation itself, compilation excluded."""
    compile_seconds: float = 0.0
    """Seconds spent compiling (or loading cached) kernels for this call."""
    cpu_seconds: float = 0.0
    """CPU seconds summed over workers, burn-in included and compilation excluded (equals
    wall_seconds on one worker)."""

    @property
    def collisions_per_second(self) -> float:
        """Collisions per wall second, compilation excluded."""
        return self.collisions / self.wall_seconds if self.wall_seconds > 0 else 0.0


@dataclasses.dataclass(frozen=True)
class Provenance:
    """Where a result came from: method, its parameters, seed and version."""

    method: str
    """``theory``, ``dsmc`` or ``md``."""
    seed: int | None = None
    """Root seed of ``numpy.random.SeedSequence`` (None for the deterministic theory)."""
    parameters: tuple = ()
    """Method parameters as sorted (name, value) pairs (frozen, hashable)."""
    version: str = VERSION
    """needlebath version."""

    @classmethod
    def of(cls, method: str, seed: int | None = None, **parameters) -> "Provenance":
        return cls(method, seed, tuple(sorted(parameters.items())))


def jsonable(x: Any) -> Any:
    """Convert numpy scalars/arrays, NamedTuples, dataclasses and non-finite floats for JSON."""
    if isinstance(x, Estimate):
        return {"value": jsonable(x.value), "error": jsonable(x.error)}
    if isinstance(x, Histogram):
        return {f: jsonable(getattr(x, f)) for f in x._fields}
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None  # JSON has no NaN/inf
    return x


@dataclasses.dataclass(frozen=True)
class EnsembleRelaxation(Relaxation):
    """A :class:`Relaxation` of a simulated ensemble (DSMC or MD) with the scene, the
    ensemble size, what it cost and where it came from."""

    scene: Any = None
    """The :class:`needlebath.Scene`."""
    replicas: int = 0
    """Ensemble size."""
    cost: Cost = Cost()
    """Collisions, candidates (or events) and seconds, over the whole ensemble."""
    provenance: Provenance = Provenance("")
    """Method, root seed, version and parameters (``task="relax"``, gamma_T0, gamma_R0, ...)."""

    def to_dict(self) -> dict:
        """JSON record: the arrays, scene, seed, version, cost and parameters."""
        c = self.cost
        return jsonable({"method": self.provenance.method, "task": "relax", "scene": self.scene.to_dict(),
                         "times": self.times, "gamma_T": self.gamma_T, "gamma_R": self.gamma_R,
                         "gamma_T_err": self.gamma_T_err, "gamma_R_err": self.gamma_R_err,
                         "replicas": self.replicas, "collisions": c.collisions, "candidates": c.candidates,
                         "wall_seconds": c.wall_seconds, "cpu_seconds": c.cpu_seconds,
                         "compile_seconds": c.compile_seconds, "seed": self.provenance.seed,
                         "version": self.provenance.version, "parameters": dict(self.provenance.parameters)})


def record(scene, provenance: Provenance, gamma_T: Estimate, gamma_R: Estimate,
           cost: Cost | None = None, **extra) -> dict:
    """The flat JSON record shared by every method (the keys of ``--json``).

    ``extra`` adds method-specific entries (autocorrelation times, diagnostics, ...).
    """
    cost = cost or Cost()
    out = {
        "method": provenance.method,
        "scene": scene.to_dict(),
        "gamma_T": gamma_T.value,
        "gamma_T_err": gamma_T.error,
        "gamma_R": gamma_R.value,
        "gamma_R_err": gamma_R.error,
        "collisions": cost.collisions,
        "candidates": cost.candidates,
        "wall_seconds": cost.wall_seconds,
        "cpu_seconds": cost.cpu_seconds,
        "compile_seconds": cost.compile_seconds,
        "collisions_per_second": cost.collisions_per_second,
        "seed": provenance.seed,
        "version": provenance.version,
        "parameters": dict(provenance.parameters),
    }
    out.update(extra)
    return jsonable(out)
