"""The result protocol shared by every method: estimates, cost, provenance, and the one
flat JSON record they all turn into.

A steady result is a frozen dataclass with ``scene``, ``gamma_T``, ``gamma_R``, ``cost``
and ``provenance`` that derives from :class:`SteadyResult`; a relaxation is a
:class:`Relaxation`. Both turn themselves into one flat JSON record with ``to_dict()``
(:func:`record`), so that `theory`, `dsmc`, `md`, `sweep` and the validation report all
speak the same keys: ``method``, ``scene``, ``gamma_T``, ``gamma_T_err``, ``gamma_R``,
``gamma_R_err``, the cost (``collisions``, ``wall_seconds``, ``collisions_per_second``,
...), ``seed``, ``version``, ``parameters``, then every other field of the result, each
:class:`Estimate` ``x`` as ``x`` and ``x_err``.
"""

from __future__ import annotations

import dataclasses
import math
from importlib import metadata
from typing import Any, ClassVar, NamedTuple

import numpy as np

__all__ = ["Estimate", "Cost", "Provenance", "Histogram", "SteadyResult", "Relaxation", "EnsembleRelaxation",
           "VERSION", "record", "jsonable"]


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
        """Difference to ``other`` in units of the combined error bar (inf if both are 0).

        Parameters
        ----------
        other : Estimate
            The estimate to compare with, in the same unit.

        Returns
        -------
        float
            (self.value - other.value) / sqrt(self.error^2 + other.error^2); when both are
            exact, 0 if they are equal and a signed inf if not.
        """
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
class Cost:
    """What a result cost to compute, counted the same way by every method (all replicas,
    burn-in excluded).

    The words mean the same in every method, record and chart (README, "Vocabulary"):
    a *collision* is a needle-point contact that is not a hop; an *encounter* is one
    two-body encounter with at least one contact (a disk passage of a point, in the MD and
    the encounter operator; one collision, in the contact operator); a *hop* is a contact
    of the v_c regularisation of a sustained contact; *events* are every event the method
    processed (thinning candidates and contacts, or the MD's heap and global events).
    """

    collisions: int = 0
    """Needle-point contacts, hops not counted (``--collisions N`` counts these)."""
    encounters: int = 0
    """Two-body encounters with at least one contact (= collisions for the contact operator)."""
    hops: int = 0
    """Regularised contacts of sustained contacts (the v_c floor; 0 without it)."""
    events: int = 0
    """Every event processed: thinning candidates (and contacts, for the encounter
    operator), or the MD's heap and global events."""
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
        """The provenance of a run of ``method`` with its seed and parameters.

        Parameters
        ----------
        method : str
            The rung that ran: ``theory``, ``dsmc`` or ``md``.
        seed : int, optional
            The root seed (None for the deterministic theory).
        **parameters
            The method's options (burn-in, operator, box, ...), stored sorted by name.

        Returns
        -------
        Provenance
            With the package version.
        """
        return cls(method, seed, tuple(sorted(parameters.items())))


def jsonable(x: Any) -> Any:
    """Convert numpy scalars/arrays, NamedTuples, dataclasses and non-finite floats for JSON.

    Parameters
    ----------
    x : object
        A value, or nested containers of them.

    Returns
    -------
    object
        The same data as dicts, lists, Python floats and ints; non-finite floats as None.
    """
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


def _head(scene, provenance: Provenance, cost: Cost | None, task: str | None = None) -> dict:
    """The keys every record starts with: method, (task,) scene; cost, seed, version and
    parameters come after the gammas (see :func:`record`)."""
    out = {"method": provenance.method}
    if task is not None:
        out["task"] = task
    out["scene"] = scene.to_dict() if scene is not None else None
    return out


def _tail(provenance: Provenance, cost: Cost | None) -> dict:
    cost = cost or Cost()
    return {"collisions": cost.collisions, "encounters": cost.encounters, "hops": cost.hops, "events": cost.events,
            "wall_seconds": cost.wall_seconds,
            "cpu_seconds": cost.cpu_seconds, "compile_seconds": cost.compile_seconds,
            "collisions_per_second": cost.collisions_per_second, "seed": provenance.seed,
            "version": provenance.version, "parameters": dict(provenance.parameters)}


def _flat(name: str, value, out: dict) -> None:
    """Write one field into a record: an Estimate as ``name`` and ``name_err``."""
    if isinstance(value, Estimate):
        out[name] = value.value
        out[name + "_err"] = value.error
    else:
        out[name] = value


class SteadyResult:
    """Mixin of the steady results of every method: the generic flat record.

    The record holds the head (method, scene), gamma_T and gamma_R with their errors, the
    cost, seed, version and parameters, then every other dataclass field of the result in
    the order declared (an :class:`Estimate` as ``x`` and ``x_err``), except those named
    in ``record_omit`` (per-replica arrays kept in Python only), then the properties named
    in ``record_extra``.
    """

    record_omit: ClassVar[tuple] = ()
    record_extra: ClassVar[tuple] = ()
    _core: ClassVar[frozenset] = frozenset({"scene", "gamma_T", "gamma_R", "cost", "provenance"})

    def to_dict(self) -> dict:
        """The flat JSON record of the result (the keys of ``--json``).

        Returns
        -------
        dict
            The record: method, task, scene fields, gamma_T, gamma_R and their ``_err``, the cost,
            seed, version, parameters and the result's own fields.
        """
        out = _head(self.scene, self.provenance, self.cost)
        for q in ("gamma_T", "gamma_R"):
            v = getattr(self, q)
            out[q], out[q + "_err"] = (v.value, v.error) if isinstance(v, Estimate) else (v, 0.0)
        out.update(_tail(self.provenance, self.cost))
        for f in dataclasses.fields(self):
            if f.name not in self._core and f.name not in self.record_omit:
                _flat(f.name, getattr(self, f.name), out)
        for name in self.record_extra:
            _flat(name, getattr(self, name), out)
        return jsonable(out)


@dataclasses.dataclass(frozen=True)
class Relaxation:
    """gamma_T(t), gamma_R(t) on a time grid (time in units of L sqrt(M/T)), with the scene,
    what it cost and where it came from."""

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
    scene: Any = None
    """The :class:`needlebath.Scene`."""
    cost: Cost = Cost()
    """Collisions, encounters, hops, events and seconds, over the whole ensemble."""
    provenance: Provenance = Provenance("")
    """Method, root seed, version and parameters (gamma_T0, gamma_R0, ...)."""

    record_omit: ClassVar[tuple] = ()

    def to_dict(self) -> dict:
        """The flat JSON record: head (method, ``task: relax``, scene), the arrays, the cost,
        seed, version, parameters and the other fields of the relaxation.

        Returns
        -------
        dict
            The record: method, ``task: relax``, scene, ``times``, ``gamma_T``, ``gamma_R`` (and
            their ``_err``), the cost, seed, version and parameters.
        """
        out = _head(self.scene, self.provenance, self.cost, task="relax")
        for name in ("times", "gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err"):
            out[name] = getattr(self, name)
        out.update(_tail(self.provenance, self.cost))
        skip = {"times", "gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err", "scene", "cost", "provenance"}
        for f in dataclasses.fields(self):
            if f.name not in skip and f.name not in self.record_omit:
                _flat(f.name, getattr(self, f.name), out)
        return jsonable(out)


@dataclasses.dataclass(frozen=True)
class EnsembleRelaxation(Relaxation):
    """A :class:`Relaxation` of a simulated ensemble (DSMC or MD): also its size."""

    replicas: int = 0
    """Ensemble size."""


def record(scene, provenance: Provenance, gamma_T: Estimate, gamma_R: Estimate,
           cost: Cost | None = None, **extra) -> dict:
    """The flat JSON record of a steady result built by hand (a failed point of a sweep,
    a stand-in method of the tests): the keys of :class:`SteadyResult` records.

    Parameters
    ----------
    scene : Scene
        The scene of the point.
    provenance : Provenance
        Method, seed, version and parameters.
    gamma_T, gamma_R : Estimate
        The temperature ratios with their error bars.
    cost : Cost, optional
        What the point cost.
    **extra
        Further fields of the record.

    Returns
    -------
    dict
        The flat JSON record.
    """
    out = _head(scene, provenance, cost)
    out.update({"gamma_T": gamma_T.value, "gamma_T_err": gamma_T.error,
                "gamma_R": gamma_R.value, "gamma_R_err": gamma_R.error})
    out.update(_tail(provenance, cost))
    out.update(extra)
    return jsonable(out)
