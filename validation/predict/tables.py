"""The tables predict reads: the tolerance, the density law a n (:class:`DensityLaw`) and the
encounter DSMC's work-precision law error = c N^-1/2 (:class:`WorkPrecision`), with their readers
and writers.

The package's own tables are ``validation/density_law.json`` and ``validation/work_precision.json``,
package data of ``needlebath.validation``, found beside this subpackage.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from needlebath.scene import InputError, Scene

__all__ = ["MAX_DENSITY", "ENCOUNTER_REPLICAS", "SIZING_SAFETY", "OUTSIDE_FACTOR", "DensitySlopes", "DensityLaw",
           "WorkPrecision", "parse_tolerance", "work_precision_from_records"]

#: Largest n L^2 at which the linear density law a n was measured to hold (README, "Known limitations").
MAX_DENSITY = 0.3
#: Replicas of an encounter DSMC run (as the atlas' nodes, whose error law it uses).
ENCOUNTER_REPLICAS = 16
#: The work-precision constant c read at the nearest tabulated needle is multiplied by this
#: (between nodes c changes by up to about 30 % per step on the atlas grid).
SIZING_SAFETY = 1.3
#: A needle outside the work-precision table's range gets its nearest edge entry's c times this.
OUTSIDE_FACTOR = 2.0

#: The folder of ``needlebath.validation``, whose package data holds the shipped tables.
_HERE = Path(__file__).resolve().parents[1]
_DENSITY_LAW_FILE = _HERE / "density_law.json"
_WORK_PRECISION_FILE = _HERE / "work_precision.json"
_DENSITY_FORMAT = ("needlebath-density-law", 1)
_WORK_FORMAT = ("needlebath-work-precision", 1)
_Q = ("gamma_T", "gamma_R")


# --- the tolerance ---------------------------------------------------------------------------

def parse_tolerance(value) -> float:
    """A relative tolerance from a number (``0.01``) or a percentage (``"1%"``).

    Parameters
    ----------
    value : float or str
        The tolerance, relative (dimensionless), or a string ending in ``%``.

    Returns
    -------
    float
        tau in (0, 1).

    Raises
    ------
    InputError
        For a value that is not a finite number in (0, 1).
    """
    x = value
    if isinstance(value, str):
        t = value.strip()
        try:
            x = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
        except ValueError:
            raise InputError(f"tolerance must be a number such as 0.01 or 1%, got {value!r}") from None
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) or not math.isfinite(x):
        raise InputError(f"tolerance must be a finite number such as 0.01 or 1%, got {value!r}")
    if not 0.0 < x < 1.0:
        raise InputError(f"tolerance must be in (0, 1) (relative; 1% = 0.01), got {value!r}")
    return float(x)


# --- the density law ---------------------------------------------------------------------------

class DensitySlopes(NamedTuple):
    """The density law at queried needles, arrays of the query shape (NaN where not known)."""

    gamma_T: np.ndarray
    """Slope a of gamma_T, d gamma_T / d(n L^2) at n -> 0 (per unit n L^2)."""
    gamma_T_err: np.ndarray
    """Its 1-sigma error bar."""
    gamma_R: np.ndarray
    """Slope a of gamma_R (per unit n L^2)."""
    gamma_R_err: np.ndarray
    """Its 1-sigma error bar."""
    known: np.ndarray
    """Whether the needle lies in the cell of a measured needle."""


def _read_record(path, what: str) -> dict:
    """The JSON record of a file, with one-line errors naming ``what`` it should be."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read the {what} {path}: {exc.strerror or exc}") from None
    except ValueError:
        raise InputError(f"the {what} {path} is not JSON") from None


def _coords(alpha, mass_ratio, inertia) -> np.ndarray:
    a, m, i = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, mass_ratio, inertia)))
    return np.stack([a, np.log10(m), np.log10(i)], axis=-1)


@dataclasses.dataclass(frozen=True, eq=False)
class DensityLaw:
    """Slopes a of the leading density correction gamma(n) = gamma(0) + a n, MD against the
    encounter limit, at measured needles, each valid in a cell around it.

    A needle is known when it lies in an entry's cell: abs(alpha - alpha_j) <= h_alpha,
    abs(log10 m/M - log10 m_j) <= h_m and abs(log10 I - log10 I_j) <= h_I (the entry's half-widths);
    it takes that entry's slopes (the nearest, if cells overlap). Elsewhere the law is not
    known and predict runs the MD.

    Parameters
    ----------
    entries : tuple of dict
        Each ``{"alpha", "mass_ratio", "inertia", "half_width": {"alpha", "log10_mass_ratio",
        "log10_inertia"}, "gamma_T": {"slope", "slope_err"}, "gamma_R": {...}}``.
    max_density : float
        n L^2 up to which the linear law holds.
    provenance : dict
        Where the slopes come from.
    """

    entries: tuple
    max_density: float = MAX_DENSITY
    provenance: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        e = tuple(self.entries)
        object.__setattr__(self, "entries", e)
        if not e:
            c = np.zeros((0, 3))
            h = np.zeros((0, 3))
            s = np.zeros((0, 4))
        else:
            c = _coords([x["alpha"] for x in e], [x["mass_ratio"] for x in e], [x["inertia"] for x in e])
            h = np.array([[x["half_width"][k] for k in ("alpha", "log10_mass_ratio", "log10_inertia")] for x in e],
                         dtype=float)
            s = np.array([[x[q][k] for q in _Q for k in ("slope", "slope_err")] for x in e], dtype=float)
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_h", h)
        object.__setattr__(self, "_s", s)

    @classmethod
    def from_dict(cls, record: dict) -> "DensityLaw":
        """The law of a density-law record (the content of ``density_law.json``).

        Parameters
        ----------
        record : dict
            ``format``, ``format_version``, ``max_density``, ``entries``, ``provenance``.

        Returns
        -------
        DensityLaw
            The law.

        Raises
        ------
        InputError
            For a record of another format.
        """
        if not isinstance(record, dict) or record.get("format") != _DENSITY_FORMAT[0] \
                or record.get("format_version") != _DENSITY_FORMAT[1]:
            raise InputError(f"not a needlebath density law ({_DENSITY_FORMAT[0]!r} version {_DENSITY_FORMAT[1]})")
        return cls(tuple(record["entries"]), float(record.get("max_density", MAX_DENSITY)),
                   dict(record.get("provenance") or {}))

    @classmethod
    def load(cls, path=None) -> "DensityLaw":
        """Read a density-law file; without a path, the package's (``validation/density_law.json``).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file.

        Returns
        -------
        DensityLaw
            The law.

        Raises
        ------
        InputError
            When the file cannot be read or is not a density law.
        """
        return cls.from_dict(_read_record(_DENSITY_LAW_FILE if path is None else path, "density law"))

    def to_dict(self) -> dict:
        """The density-law record (:meth:`from_dict` reads it back).

        Returns
        -------
        dict
            The record.
        """
        return {"format": _DENSITY_FORMAT[0], "format_version": _DENSITY_FORMAT[1],
                "quantity": "slope a of gamma(n) = gamma(0) + a n, MD against the encounter limit, per unit n L^2",
                "max_density": self.max_density, "entries": list(self.entries), "provenance": self.provenance}

    def slopes(self, alpha, mass_ratio, inertia) -> DensitySlopes:
        """The slopes at broadcast queries of needles (vectorised).

        Parameters
        ----------
        alpha : array_like
            Restitution in [0, 1].
        mass_ratio : array_like
            m/M, positive.
        inertia : array_like
            I/(M L^2), positive.

        Returns
        -------
        DensitySlopes
            Arrays of the broadcast shape; NaN slopes and ``known`` False outside every cell.
        """
        q = _coords(alpha, mass_ratio, inertia)
        shape = q.shape[:-1]
        flat = q.reshape(-1, 3)
        out = np.full((len(flat), 4), np.nan)
        known = np.zeros(len(flat), dtype=bool)
        if len(self._c):
            d = (flat[:, None, :] - self._c[None, :, :]) / np.maximum(self._h[None, :, :], 1e-300)
            inside = np.all(np.abs(d) <= 1.0 + 1e-12, axis=-1)
            dist = np.where(inside, np.sum(d ** 2, axis=-1), np.inf)
            j = np.argmin(dist, axis=1)
            known = np.isfinite(dist[np.arange(len(flat)), j])
            out[known] = self._s[j[known]]
        r = lambda k: out[:, k].reshape(shape)
        return DensitySlopes(r(0), r(1), r(2), r(3), known.reshape(shape))


# --- the work-precision law ---------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class WorkPrecision:
    """The encounter DSMC's cost of precision per needle: relative error = c / sqrt(N) at N
    collisions (``ENCOUNTER_REPLICAS`` replicas), and CPU seconds per collision.

    Tabulated at needles (the atlas nodes' own records: :func:`work_precision_from_records`) and
    read at the nearest one in (alpha, log10 m/M, log10 I/(M L^2)) (alpha weighted x 3, so that one
    alpha step of 0.1 counts like about a third of a decade), times :data:`SIZING_SAFETY`, and
    :data:`OUTSIDE_FACTOR` more outside the table's range.

    Parameters
    ----------
    alpha, mass_ratio, inertia : numpy.ndarray
        The tabulated needles, shape (n,).
    c : numpy.ndarray
        max over the two gammas of (error / abs(gamma)) sqrt(N), shape (n,), dimensionless.
    cpu_per_collision : numpy.ndarray
        CPU seconds per collision, shape (n,).
    provenance : dict
        Where the table comes from.
    """

    alpha: np.ndarray
    mass_ratio: np.ndarray
    inertia: np.ndarray
    c: np.ndarray
    cpu_per_collision: np.ndarray
    provenance: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        for name in ("alpha", "mass_ratio", "inertia", "c", "cpu_per_collision"):
            a = np.array(getattr(self, name), dtype=float).ravel()
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if not len(self.c) or len({len(getattr(self, n)) for n in ("alpha", "mass_ratio", "inertia", "c",
                                                                      "cpu_per_collision")}) != 1:
            raise InputError("a work-precision table needs at least one needle and equal-length columns")
        object.__setattr__(self, "_x", _coords(self.alpha, self.mass_ratio, self.inertia) * np.array([3.0, 1, 1]))

    @classmethod
    def from_dict(cls, record: dict) -> "WorkPrecision":
        """The table of a work-precision record (the content of ``work_precision.json``).

        Parameters
        ----------
        record : dict
            ``format``, ``format_version``, ``needles`` (columns ``alpha``, ``mass_ratio``,
            ``inertia``, ``c``, ``cpu_per_collision``) and ``provenance``.

        Returns
        -------
        WorkPrecision
            The table.

        Raises
        ------
        InputError
            For a record of another format.
        """
        if not isinstance(record, dict) or record.get("format") != _WORK_FORMAT[0]:
            raise InputError(f"not a needlebath work-precision table ({_WORK_FORMAT[0]!r})")
        n = record["needles"]
        return cls(n["alpha"], n["mass_ratio"], n["inertia"], n["c"], n["cpu_per_collision"],
                   dict(record.get("provenance") or {}))

    @classmethod
    def load(cls, path=None) -> "WorkPrecision":
        """Read a work-precision file; without a path, the package's (``validation/work_precision.json``).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file.

        Returns
        -------
        WorkPrecision
            The table.

        Raises
        ------
        InputError
            When the file cannot be read or is not a work-precision table.
        """
        return cls.from_dict(_read_record(_WORK_PRECISION_FILE if path is None else path, "work-precision table"))

    def to_dict(self) -> dict:
        """The work-precision record (:meth:`from_dict` reads it back).

        Returns
        -------
        dict
            The record.
        """
        return {"format": _WORK_FORMAT[0], "format_version": _WORK_FORMAT[1],
                "quantity": "relative error = c / sqrt(collisions) of the encounter DSMC "
                            f"({ENCOUNTER_REPLICAS} replicas), max over gamma_T, gamma_R; CPU s per collision",
                "needles": {k: [float(x) for x in getattr(self, k)]
                            for k in ("alpha", "mass_ratio", "inertia", "c", "cpu_per_collision")},
                "provenance": self.provenance}

    def at(self, scene: Scene) -> tuple[float, float]:
        """c and CPU seconds per collision of the encounter DSMC for the scene's needle.

        Parameters
        ----------
        scene : Scene
            The scene (its density does not enter: the encounter limit's clock only).

        Returns
        -------
        tuple of float
            (c times :data:`SIZING_SAFETY`, and :data:`OUTSIDE_FACTOR` outside the table's
            range; CPU seconds per collision of the nearest needle).
        """
        q = _coords(scene.restitution, scene.mass_ratio, scene.inertia) * np.array([3.0, 1, 1])
        j = int(np.argmin(np.sum((self._x - q) ** 2, axis=-1)))
        lo, hi = self._x.min(axis=0), self._x.max(axis=0)
        outside = bool(np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9))
        return float(self.c[j] * SIZING_SAFETY * (OUTSIDE_FACTOR if outside else 1.0)), float(self.cpu_per_collision[j])

    def with_atlas(self, atlas) -> "WorkPrecision":
        """The table with c taken from an atlas' own nodes (their error bars and collisions).

        CPU per collision is not in an atlas file: each node takes the nearest needle's of this
        table.

        Parameters
        ----------
        atlas : needlebath.validation.atlas.Atlas
            The atlas.

        Returns
        -------
        WorkPrecision
            A table over the atlas' computed nodes (alpha < 1).
        """
        a, m, i = np.meshgrid(atlas.alpha, 10 ** atlas.log10_mass_ratio, 10 ** atlas.log10_inertia, indexing="ij")
        keep = (a < 1.0) & (atlas.collisions > 0)
        n = atlas.collisions[keep]
        c = np.maximum(atlas.gamma_T_err[keep] / np.abs(atlas.gamma_T[keep]),
                       atlas.gamma_R_err[keep] / np.abs(atlas.gamma_R[keep])) * np.sqrt(n)
        cpu = [self.at(Scene(restitution=float(x), mass_ratio=float(y), inertia=float(z)))[1]
               for x, y, z in zip(a[keep], m[keep], i[keep])]
        return WorkPrecision(a[keep], m[keep], i[keep], c, cpu, {"from": "atlas nodes", **self.provenance})


def work_precision_from_records(records: list[dict], provenance: dict | None = None) -> WorkPrecision:
    """The work-precision table of encounter DSMC records (e.g. an atlas' ``points.jsonl``).

    Per needle, c = max over gamma_T, gamma_R of (error / abs(gamma)) sqrt(collisions) and CPU
    seconds per collision, each the largest over the needle's records.

    Parameters
    ----------
    records : list of dict
        Records of encounter DSMC points (``scene``, ``gamma_T``, ``gamma_T_err``, ``gamma_R``,
        ``gamma_R_err``, ``collisions``, ``cpu_seconds``); those not ``ok`` are left out.
    provenance : dict, optional
        Stored with the table.

    Returns
    -------
    WorkPrecision
        The table.
    """
    by = {}
    for r in records:
        if r.get("status", "ok") != "ok" or not r.get("collisions") or not r.get("gamma_T_err"):
            continue
        s = r["scene"]
        key = (float(s["restitution"]), float(s["mass_ratio"]), float(s["inertia"]))
        n = float(r["collisions"])
        c = max(r[q + "_err"] / abs(r[q]) for q in _Q) * math.sqrt(n)
        cpu = float(r.get("cpu_seconds") or 0.0) / n
        old = by.get(key, (0.0, 0.0))
        by[key] = (max(old[0], c), max(old[1], cpu))
    keys = sorted(by)
    return WorkPrecision([k[0] for k in keys], [k[1] for k in keys], [k[2] for k in keys],
                         [by[k][0] for k in keys], [by[k][1] for k in keys], provenance or {})

