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

__all__ = ["MAX_DENSITY", "GRID_INERTIA_BAND", "ENCOUNTER_REPLICAS", "SIZING_SAFETY", "OUTSIDE_FACTOR", "DensitySlopes", "DensityLaw",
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
    """Relative slope r of gamma_T, (1 / gamma_T(0)) d gamma_T / d(n L^2) at n -> 0 (per unit n L^2)."""
    gamma_T_err: np.ndarray
    """Its 1-sigma error bar."""
    gamma_R: np.ndarray
    """Relative slope r of gamma_R (per unit n L^2)."""
    gamma_R_err: np.ndarray
    """Its 1-sigma error bar."""
    known: np.ndarray
    """Whether the needle lies in the cell of a measured needle or inside a grid of them."""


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


#: A needle within this many decades of a grid's inertia reads the grid's interpolated slopes
#: (an assumption: the law's needles share one inertia; the MD checks at held-out scenes test it).
GRID_INERTIA_BAND = 0.1


class _SlopeGrid(NamedTuple):
    """The entries at one inertia that form a rectangular grid in (alpha, log10 m/M)."""

    log_inertia: float
    alphas: np.ndarray
    log_masses: np.ndarray
    values: np.ndarray
    """Relative slopes and errors, shape (alphas, masses, 4), NaN where an entry is missing."""

    def interpolate(self, alpha, log_mass):
        """(rows of 4: bilinear slopes and their errors, inside) at arrays of queries."""
        ia = np.clip(np.searchsorted(self.alphas, alpha, side="right") - 1, 0, len(self.alphas) - 2)
        im = np.clip(np.searchsorted(self.log_masses, log_mass, side="right") - 1, 0, len(self.log_masses) - 2)
        inside = (alpha >= self.alphas[0] - 1e-12) & (alpha <= self.alphas[-1] + 1e-12) \
            & (log_mass >= self.log_masses[0] - 1e-12) & (log_mass <= self.log_masses[-1] + 1e-12)
        ta = np.clip((alpha - self.alphas[ia]) / (self.alphas[ia + 1] - self.alphas[ia]), 0.0, 1.0)
        tm = np.clip((log_mass - self.log_masses[im]) / (self.log_masses[im + 1] - self.log_masses[im]), 0.0, 1.0)
        corners = np.stack([self.values[ia, im], self.values[ia + 1, im], self.values[ia, im + 1],
                            self.values[ia + 1, im + 1]], axis=1)  # (queries, 4 corners, 4)
        w = np.stack([(1 - ta) * (1 - tm), ta * (1 - tm), (1 - ta) * tm, ta * tm], axis=1)
        inside &= np.all(np.isfinite(corners[:, :, 0]), axis=1)
        out = np.full((len(alpha), 4), np.nan)
        for k in (0, 2):  # gamma_T, gamma_R: value, then error
            r = corners[:, :, k]
            spread = np.max(r, axis=1) - np.min(r, axis=1)
            out[:, k] = np.sum(w * r, axis=1)
            out[:, k + 1] = np.hypot(np.max(corners[:, :, k + 1], axis=1), spread)
        return out, inside


def _relative_slopes(entry) -> list:
    """An entry's relative slopes r = a / gamma(0) and their errors: r_T, err, r_R, err."""
    return [entry[q][k] / abs(entry[q]["limit"]) for q in _Q for k in ("slope", "slope_err")]


def _slope_grids(entries) -> tuple:
    """The rectangular grids the entries form, one per inertia with at least 2 x 2 needles."""
    by_inertia: dict = {}
    for x in entries:
        by_inertia.setdefault(round(math.log10(x["inertia"]), 9), []).append(x)
    grids = []
    for li, xs in sorted(by_inertia.items()):
        alphas = np.array(sorted({float(x["alpha"]) for x in xs}))
        masses = np.array(sorted({round(math.log10(x["mass_ratio"]), 9) for x in xs}))
        if len(alphas) < 2 or len(masses) < 2:
            continue
        values = np.full((len(alphas), len(masses), 4), np.nan)
        for x in xs:
            i = int(np.searchsorted(alphas, float(x["alpha"])))
            j = int(np.searchsorted(masses, round(math.log10(x["mass_ratio"]), 9)))
            values[i, j] = _relative_slopes(x)
        grids.append(_SlopeGrid(float(li), alphas, masses, values))
    return tuple(grids)


@dataclasses.dataclass(frozen=True, eq=False)
class DensityLaw:
    """Slopes a of the leading density correction gamma(n) = gamma(0) (1 + r n), MD against the
    encounter limit, at measured needles; read as relative slopes r = a / gamma(0) (per unit n L^2).

    A needle is known in two ways.

    - In an entry's cell: abs(alpha - alpha_j) <= h_alpha, abs(log10 m/M - log10 m_j) <= h_m and
      abs(log10 I - log10 I_j) <= h_I (the entry's half-widths); it takes that entry's slopes (the
      nearest, if cells overlap).
    - Between entries: where the entries at one inertia I_g form a rectangular grid in
      (alpha, log10 m/M), a needle inside one of its cells (all four corners measured) and within
      :data:`GRID_INERTIA_BAND` decades of I_g takes the bilinear interpolation of the corners'
      relative slopes. Its error bar adds, in quadrature, the largest corner error and the spread
      (max - min) of the corner slopes over the cell: the law is taken to be known only to within
      that spread. (Half the spread was tried and failed: :meth:`leave_one_out` on the shipped grid
      put gamma_R at alpha = 0.1, M = m, 3.4 of those error bars from its measurement, the slope
      having a minimum in m/M there; with the whole spread every entry it tests is within 2.)

    Elsewhere the law is not known and predict runs the MD.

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
            # relative slopes r = a / gamma(0) and their errors
            s = np.array([_relative_slopes(x) for x in e], dtype=float)
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_h", h)
        object.__setattr__(self, "_s", s)
        object.__setattr__(self, "_grids", _slope_grids(e))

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
            diff = flat[:, None, :] - self._c[None, :, :]
            h = self._h[None, :, :]
            inside = np.all(np.abs(diff) <= h * (1.0 + 1e-12) + 1e-12, axis=-1)
            d = diff / np.where(h > 0, h, 1.0)
            dist = np.where(inside, np.sum(d ** 2, axis=-1), np.inf)
            j = np.argmin(dist, axis=1)
            known = np.isfinite(dist[np.arange(len(flat)), j])
            out[known] = self._s[j[known]]
        for grid in self._grids:
            todo = ~known & (np.abs(flat[:, 2] - grid.log_inertia) <= GRID_INERTIA_BAND + 1e-12)
            if todo.any():
                got, inside = grid.interpolate(flat[todo, 0], flat[todo, 1])
                idx = np.flatnonzero(todo)[inside]
                out[idx] = got[inside]
                known[idx] = True
        r = lambda k: out[:, k].reshape(shape)
        return DensitySlopes(r(0), r(1), r(2), r(3), known.reshape(shape))

    def leave_one_out(self) -> list[dict]:
        """The grid rule measured on the grid: each entry inside its grid (not at a corner of it)
        predicted from the coarser grid that remains without its row and column.

        For an entry whose alpha is interior to its grid, every entry at that alpha is dropped; for
        one whose m/M is interior, every entry at that m/M; the entry is then read from the grid left
        (cells switched off, so that only the interpolation answers) and compared with its own
        measurement: z = (predicted - measured) / (predicted error (+) measured error), per gamma.

        Returns
        -------
        list of dict
            ``{"alpha", "mass_ratio", "inertia", q: {"measured", "predicted", "predicted_err", "z"}}``
            per entry tested (relative slopes, per unit n L^2).
        """
        out = []
        for j, x in enumerate(self.entries):
            li, lm = round(math.log10(x["inertia"]), 9), round(math.log10(x["mass_ratio"]), 9)
            grid = next((g for g in self._grids if round(g.log_inertia, 9) == li), None)
            if grid is None:
                continue
            drop_a = grid.alphas[0] < x["alpha"] < grid.alphas[-1]
            drop_m = grid.log_masses[0] < lm < grid.log_masses[-1]
            if not (drop_a or drop_m):
                continue
            rest = tuple(dict(y, half_width={"alpha": 0.0, "log10_mass_ratio": 0.0, "log10_inertia": 0.0})
                         for y in self.entries
                         if not ((drop_a and y["alpha"] == x["alpha"])
                                 or (drop_m and round(math.log10(y["mass_ratio"]), 9) == lm)))
            got = DensityLaw(rest, self.max_density).slopes(x["alpha"], x["mass_ratio"], x["inertia"])
            if not bool(got.known):
                continue
            row = {"alpha": x["alpha"], "mass_ratio": x["mass_ratio"], "inertia": x["inertia"]}
            for k, q in enumerate(_Q):
                meas, meas_err = self._s[j, 2 * k], self._s[j, 2 * k + 1]
                pred, pred_err = float(getattr(got, q)), float(getattr(got, q + "_err"))
                row[q] = {"measured": float(meas), "predicted": pred, "predicted_err": pred_err,
                          "z": float((pred - meas) / math.hypot(pred_err, meas_err))}
            out.append(row)
        return out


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
        """The table with c taken from an atlas' own nodes (their error bars and collisions), the
        nodes of its refinement grid included.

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
        cols = {k: [] for k in ("alpha", "mass_ratio", "inertia", "c")}
        for grid in (atlas, getattr(atlas, "refinement", None)):
            if grid is None:
                continue
            a, m, i = np.meshgrid(grid.alpha, 10 ** grid.log10_mass_ratio, 10 ** grid.log10_inertia, indexing="ij")
            keep = (a < 1.0) & (grid.collisions > 0)
            if grid is not atlas:  # the refinement's own nodes only: the others are the base grid's
                keep &= ~np.isin(grid.log10_inertia, atlas.log10_inertia)[None, None, :]
            c = np.maximum(grid.gamma_T_err[keep] / np.abs(grid.gamma_T[keep]),
                           grid.gamma_R_err[keep] / np.abs(grid.gamma_R[keep])) * np.sqrt(grid.collisions[keep])
            for k, v in zip(cols, (a[keep], m[keep], i[keep], c)):
                cols[k].append(v)
        a, m, i, c = (np.concatenate(v) for v in cols.values())
        # the nearest needle of this table for each node, as :meth:`at` finds it (the same
        # squared differences, summed in the same order), for all nodes at once
        q = _coords(a, m, i) * np.array([3.0, 1, 1])
        d2 = sum((q[:, k, None] - self._x[None, :, k]) ** 2 for k in range(3))
        j = np.argmin(d2, axis=1)
        return WorkPrecision(a, m, i, c, self.cpu_per_collision[j], {"from": "atlas nodes", **self.provenance})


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

