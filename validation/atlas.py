"""The atlas of the dilute limit: the encounter operator tabulated on a fixed grid of needles,
and its interpolation.

The encounter DSMC (``needlebath.dsmc.run(scene, N, operator="encounter")``, default collapse
model: the exact slide) is the exact n -> 0 limit of the explicit bath. It is tabulated here on
the rectilinear grid

- alpha: :data:`ALPHAS` = 0, 0.02, 0.05, 0.1, 0.2, ..., 0.9, 0.95, plus alpha = 1, where the limit is
  equipartition, gamma_T = gamma_R = 1 exactly (not computed, error 0);
- m/M: :data:`MASS_RATIOS` = ``numpy.geomspace(0.01, 100, 9)``;
- I/(M L^2): :data:`INERTIAS` = ``numpy.geomspace(1/16, 1, 4)``,

each node an ordinary validation :class:`~needlebath.validation.points.Point` (density
n L^2 = 1: in the encounter limit the density only sets the clock), so that
:func:`~needlebath.validation.executors.run_points` runs them resumably, on local workers or
a Dask cluster, with the same numbers whatever the workers.

Passes. Pass 0 runs every node at :data:`PASS0_COLLISIONS`. Pass k >= 1 adds one point
(``repeat=k``) to every node whose pooled relative error bar (1 sigma) in either gamma is above
:data:`TARGET`; its collisions (:func:`topup_collisions`) are sized from the measured error by
error ~ N^-1/2 to bring the pooled error to :data:`REACH`, rounded up to two significant
figures and held in [:data:`MIN_TOPUP`, :data:`POINT_MAX`]. A node's points are pooled by
inverse variance (:func:`pool`). Top-up points are derived from the records of the passes
before them only, so a rerun derives the same points (same keys, same seeds) and computes
nothing twice.

Held-out scenes (:data:`HELD_OUT`): scenes that are not nodes, drawn at random with
:data:`HELD_OUT_SEED`, each run at :data:`HELD_OUT_FACTOR` = 4 times the pooled collisions of
its nearest computed node of the base grid after pass :data:`HELD_OUT_SIZING_PASS` (so that
a later top-up pass does not change them; "4x the node precision" is read as 4x the
collisions, so that, with error ~ N^-1/2, its error bars are about half the node's), split
into points of at most :data:`POINT_MAX`. They measure the interpolation error (:func:`held_out_error`).

The atlas file (:func:`build` writes ``OUT/atlas.json``; :meth:`Atlas.to_dict`) holds the axes,
the pooled node values with their errors and collisions, the theory at the nodes, the held-out
comparison, and the provenance. :class:`Atlas` interpolates the ratio limit / theory (smoother
than either; the theory is exact and vectorised by :func:`needlebath.theory.solve_grid`) by a
cubic spline on (alpha, log10 m/M, log10 I/(M L^2)).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import os
import shlex
import time
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from needlebath.limits import check_seed
from needlebath.result import VERSION, Estimate, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation.spline import TensorSpline

__all__ = ["ALPHAS", "ALPHA_AXIS", "MASS_RATIOS", "INERTIAS", "REFINED_MASS_RATIOS", "REFINED_INERTIAS",
           "DENSITY", "REPLICAS", "PASS0_COLLISIONS", "TARGET", "REACH", "MIN_TOPUP", "POINT_MAX",
           "DEFAULT_PASSES", "HELD_OUT_SEED", "HELD_OUT_COUNT", "HELD_OUT", "HELD_OUT_FACTOR",
           "HELD_OUT_SIZING_PASS", "FORMAT", "Pooled", "AtlasValues", "Atlas", "node_scenes", "node_point",
           "pass0_points", "pool", "relative_error", "topup_collisions", "topup_points", "held_out_scenes",
           "nearest_node", "held_out_points", "excess_relative", "held_out_error", "assemble", "build",
           "interpolation_cost"]

#: The computed alpha nodes (normal restitution); dense near 0, where the slide sets in.
ALPHAS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)
#: The alpha axis of the atlas: the computed nodes and alpha = 1 (equipartition, exact).
ALPHA_AXIS = ALPHAS + (1.0,)
# The m/M and I axes are written out (they enter the point keys, hence the seeds, and
# numpy.geomspace is not the same to the last bit on every CPU): the bits of the stored points
# (benchmarks/atlas/points.jsonl); tests/test_budget_grids.py holds them to the exact grids.
#: The mass ratio nodes m/M, ``numpy.geomspace(0.01, 100, 9)``.
MASS_RATIOS = (0.01, 0.03162277660168379, 0.1, 0.31622776601683794, 1.0, 3.1622776601683795, 10.0,
               31.622776601683793, 100.0)
#: The inertia nodes I/(M L^2), ``numpy.geomspace(1/16, 1, 4)``.
INERTIAS = (0.0625, 0.15749013123685912, 0.39685026299204984, 1.0)
#: The refinement grid's m/M nodes: the light needles, m/M >= 10^-1/2 (there the limit's ratio to the
#: theory bends most along I; measured: 0.68 % off midway between two I nodes at m/M = 10).
REFINED_MASS_RATIOS = MASS_RATIOS[3:]
#: The refinement grid's I nodes: :data:`INERTIAS` and the geometric midpoints between them,
#: ``numpy.geomspace(1/16, 1, 7)``.
REFINED_INERTIAS = (0.0625, 0.09921256574801246, 0.15749013123685912, 0.25, 0.39685026299204984,
                    0.6299605249474366, 1.0)
#: Bath density n L^2 of every atlas point (in the encounter limit it only sets the clock).
DENSITY = 1.0
#: Independent replicas per point (error bars from replicas, raised to blocking when larger).
REPLICAS = 16
#: Collisions per node in pass 0.
PASS0_COLLISIONS = 10**6
#: Relative error bar (1 sigma) every node should reach in both gammas.
TARGET = 1e-3
#: Relative error bar a top-up point is sized to reach (a margin below TARGET for the noise of the
#: measured error bar itself).
REACH = 9e-4
#: Fewest collisions of a top-up point (a smaller point's own error bar is poorly measured).
MIN_TOPUP = 10**6
#: Most collisions of one point, so that a pass stays bounded (about 200 CPU s at M = m).
POINT_MAX = 2 * 10**8
#: Passes :func:`build` runs by default: pass 0 and three top-up passes.
DEFAULT_PASSES = 4
#: Seed of the held-out scenes' draw (the scenes, not their runs: those get the build's seed).
HELD_OUT_SEED = 2004
#: Number of held-out scenes.
HELD_OUT_COUNT = 32
#: A held-out scene runs this many times the pooled collisions of its nearest node.
HELD_OUT_FACTOR = 4
#: ... pooled over the passes up to this one (later top-ups leave the held-out scenes as they are).
HELD_OUT_SIZING_PASS = 1
#: Decades of m/M below the refinement grid over which its correction is tapered to zero (one
#: base-grid step).
TAPER = 0.5
#: The atlas file's format name and version (2: an optional ``refinement`` grid).
FORMAT = ("needlebath-atlas", 2)
#: The format versions :meth:`Atlas.from_dict` reads.
_READ_VERSIONS = (1, 2)

_AXIS_NAMES = ("alpha", "log10_mass_ratio", "log10_inertia")
#: Closeness in the atlas coordinates under which a query is taken to be on a node (round-off).
_ON_NODE = 1e-12


class Pooled(NamedTuple):
    """The independent points of one node (or one held-out scene), pooled by inverse variance."""

    gamma_T: Estimate
    """Pooled gamma_T = <M v^2>/(2T) with its 1-sigma error bar."""
    gamma_R: Estimate
    """Pooled gamma_R = <I omega^2>/T with its 1-sigma error bar."""
    collisions: int
    """Collisions summed over the points."""
    points: int
    """Number of points pooled."""
    cpu_seconds: float
    """CPU seconds summed over the points (compilation excluded)."""


class AtlasValues(NamedTuple):
    """What :meth:`Atlas.interpolate` returns, each an array of the broadcast query shape."""

    gamma_T: np.ndarray
    """The encounter limit's gamma_T, interpolated."""
    gamma_R: np.ndarray
    """The encounter limit's gamma_R, interpolated."""
    gamma_T_err: np.ndarray
    """The nodes' statistical error bar (1 sigma) of gamma_T, interpolated (linearly, relative);
    the interpolation error is not included (``Atlas.held_out``)."""
    gamma_R_err: np.ndarray
    """The nodes' statistical error bar (1 sigma) of gamma_R, interpolated likewise."""


# --- the grid and its points ------------------------------------------------------------------

def node_scenes() -> list[Scene]:
    """The computed nodes' scenes: the base grid's, alpha slowest, then m/M, then I (alpha = 1
    excluded), then the refinement grid's new ones (its I midpoints) in the same order.

    Returns
    -------
    list of Scene
        ``len(ALPHAS) * len(MASS_RATIOS) * len(INERTIAS)`` base scenes, then
        ``len(ALPHAS) * len(REFINED_MASS_RATIOS) * (len(REFINED_INERTIAS) - len(INERTIAS))``
        refinement scenes, at density :data:`DENSITY`.
    """
    base = [Scene(restitution=a, mass_ratio=m, inertia=i, density=DENSITY)
            for a in ALPHAS for m in MASS_RATIOS for i in INERTIAS]
    return base + [Scene(restitution=a, mass_ratio=m, inertia=i, density=DENSITY)
                   for a in ALPHAS for m in REFINED_MASS_RATIOS for i in REFINED_INERTIAS if i not in INERTIAS]


def node_point(scene: Scene, collisions: int, repeat: int):
    """The atlas point of one scene: the encounter DSMC with :data:`REPLICAS` replicas.

    Parameters
    ----------
    scene : Scene
        A node's or a held-out scene.
    collisions : int
        Collisions of the point, total over replicas.
    repeat : int
        Its repetition index (the pass, or the part of a held-out scene): only changes the seed.

    Returns
    -------
    needlebath.validation.points.Point
        ``Point.make("dsmc", scene, operator="encounter", collisions=..., replicas=16, repeat=...)``.
    """
    from needlebath.validation.points import Point
    return Point.make("dsmc", scene, operator="encounter", collisions=int(collisions), replicas=REPLICAS,
                      repeat=int(repeat))


def pass0_points() -> list:
    """Pass 0: every computed node at :data:`PASS0_COLLISIONS`, ``repeat=0``.

    Returns
    -------
    list of Point
        In the order of :func:`node_scenes`.
    """
    return [node_point(s, PASS0_COLLISIONS, 0) for s in node_scenes()]


def _node_index(scene: Scene) -> tuple[int, int, int] | None:
    """The (alpha, m/M, I) indices of a node's scene, None for a scene off the grid."""
    try:
        return (ALPHAS.index(scene.restitution), MASS_RATIOS.index(scene.mass_ratio),
                INERTIAS.index(scene.inertia))
    except ValueError:
        return None


# --- pooling and top-ups ------------------------------------------------------------------------

def pool(records: list[dict]) -> Pooled | None:
    """Pool independent points of one scene by inverse variance, each gamma separately.

    x = sum(w_i x_i) / sum(w_i), error = 1 / sqrt(sum(w_i)), w_i = 1 / error_i^2. Records whose
    status is not ``ok`` or without a positive finite error bar are left out.

    Parameters
    ----------
    records : list of dict
        Records of :func:`~needlebath.validation.executors.run_point` (``gamma_T``,
        ``gamma_T_err``, ``gamma_R``, ``gamma_R_err``, ``collisions``, ``cpu_seconds``).

    Returns
    -------
    Pooled or None
        None when no record is usable.
    """
    good = [r for r in records if r.get("status", "ok") == "ok"
            and all(r.get(q) is not None and math.isfinite(r[q]) for q in ("gamma_T", "gamma_R"))
            and all(r.get(q) is not None and math.isfinite(r[q]) and r[q] > 0
                    for q in ("gamma_T_err", "gamma_R_err"))]
    if not good:
        return None
    est = {}
    for q in ("gamma_T", "gamma_R"):
        w = np.array([1.0 / r[q + "_err"] ** 2 for r in good])
        x = np.array([r[q] for r in good])
        est[q] = Estimate(float(np.sum(w * x) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w))))
    return Pooled(est["gamma_T"], est["gamma_R"], int(sum(int(r.get("collisions") or 0) for r in good)), len(good),
                  float(sum(float(r.get("cpu_seconds") or 0.0) for r in good)))


def relative_error(pooled: Pooled) -> float:
    """The larger relative error bar of the two gammas, error / abs(value).

    Parameters
    ----------
    pooled : Pooled
        A node's pooled estimates.

    Returns
    -------
    float
        max(gamma_T.error / abs(gamma_T), gamma_R.error / abs(gamma_R)), dimensionless.
    """
    return max(e.error / abs(e.value) for e in (pooled.gamma_T, pooled.gamma_R))


def _round_up(n: float, digits: int = 2) -> int:
    """``n`` rounded up to ``digits`` significant figures (stable keys whatever the last bits)."""
    if n <= 0:
        return 0
    scale = 10 ** max(0, math.floor(math.log10(n)) - digits + 1)
    return int(math.ceil(n / scale - 1e-9) * scale)


def topup_collisions(rel_error: float, collisions: int) -> int:
    """Collisions of a node's next point, sized by error ~ N^-1/2 to reach :data:`REACH`.

    With pooled relative error e at N collisions, the pooled total needed is N (e / REACH)^2, so
    the new point gets N ((e / REACH)^2 - 1), rounded up to two significant figures and held in
    [:data:`MIN_TOPUP`, :data:`POINT_MAX`]; 0 when e <= :data:`TARGET` (no top-up).

    Parameters
    ----------
    rel_error : float
        The node's pooled relative error bar (:func:`relative_error`), dimensionless.
    collisions : int
        Collisions already pooled at the node.

    Returns
    -------
    int
        Collisions of the top-up point, or 0.

    Raises
    ------
    InputError
        For a negative or non-finite error, or a non-positive collision count.
    """
    if not (math.isfinite(rel_error) and rel_error >= 0):
        raise InputError(f"relative error must be a finite number >= 0, got {rel_error!r}")
    if not collisions > 0:
        raise InputError(f"collisions must be positive, got {collisions!r}")
    if rel_error <= TARGET:
        return 0
    need = collisions * ((rel_error / REACH) ** 2 - 1.0)
    return int(min(POINT_MAX, max(MIN_TOPUP, _round_up(need))))


def topup_points(pooled: dict, repeat: int) -> list:
    """The top-up pass ``repeat``: one point for every node above :data:`TARGET`.

    Parameters
    ----------
    pooled : dict
        Node scene -> :class:`Pooled` (or None for a node without a usable record: it gets no
        top-up, it is listed among the failed nodes).
    repeat : int
        The pass index (>= 1), the points' ``repeat``.

    Returns
    -------
    list of Point
        In the order of ``pooled``.
    """
    out = []
    for scene, p in pooled.items():
        if p is None:
            continue
        n = topup_collisions(relative_error(p), p.collisions)
        if n:
            out.append(node_point(scene, n, repeat))
    return out


# --- held-out scenes ----------------------------------------------------------------------------

def held_out_scenes(count: int = HELD_OUT_COUNT, seed: int = HELD_OUT_SEED) -> tuple[Scene, ...]:
    """Scenes drawn at random over the atlas range: alpha uniform in [0, 1), log m/M uniform in
    [log 0.01, log 100], log I/(M L^2) uniform in [log 1/16, 0].

    alpha is rounded to 4 decimals, m/M and I to 4 significant figures (readable tables, and
    keys that do not depend on the last bits of a draw); a draw that lands on a node is redrawn.

    Parameters
    ----------
    count : int
        How many scenes.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    tuple of Scene
        At density :data:`DENSITY`.
    """
    rng = np.random.default_rng(check_seed(seed))
    lo_m, hi_m = math.log10(MASS_RATIOS[0]), math.log10(MASS_RATIOS[-1])
    lo_i, hi_i = math.log10(INERTIAS[0]), math.log10(INERTIAS[-1])
    out = []
    while len(out) < count:
        a, x, y = rng.random(3)
        scene = Scene(restitution=round(float(a), 4),
                      mass_ratio=float(f"{10 ** (lo_m + (hi_m - lo_m) * x):.4g}"),
                      inertia=float(f"{10 ** (lo_i + (hi_i - lo_i) * y):.4g}"), density=DENSITY)
        if _node_index(scene) is None:
            out.append(scene)
    return tuple(out)


@functools.lru_cache(maxsize=1)
def _held_out() -> tuple[Scene, ...]:
    """:data:`HELD_OUT`, drawn once, when first asked for (the draw imports numpy.random, which
    an answer of predict does not need)."""
    return held_out_scenes()


def __getattr__(name):
    # HELD_OUT: the held-out scenes of the atlas, held_out_scenes() with the stated seed and count
    if name == "HELD_OUT":
        return _held_out()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def nearest_node(scene: Scene) -> Scene:
    """The computed node nearest to ``scene`` in (alpha, log10 m/M, log10 I).

    On a rectilinear grid the nearest node in any axis-weighted Euclidean metric is the
    nearest value on each axis; alpha = 1 is not a computed node, so alpha snaps to
    :data:`ALPHAS`.

    Parameters
    ----------
    scene : Scene
        Any scene in the atlas range.

    Returns
    -------
    Scene
        The node's scene.
    """
    a = ALPHAS[int(np.argmin(np.abs(np.array(ALPHAS) - scene.restitution)))]
    m = MASS_RATIOS[int(np.argmin(np.abs(np.log10(MASS_RATIOS) - math.log10(scene.mass_ratio))))]
    i = INERTIAS[int(np.argmin(np.abs(np.log10(INERTIAS) - math.log10(scene.inertia))))]
    return Scene(restitution=a, mass_ratio=m, inertia=i, density=DENSITY)


def held_out_points(scene: Scene, node_collisions: int) -> list:
    """A held-out scene's points: :data:`HELD_OUT_FACTOR` times its nearest node's pooled
    collisions, in equal parts (rounded up) of at most :data:`POINT_MAX` (``repeat`` = the part).

    Parameters
    ----------
    scene : Scene
        The held-out scene.
    node_collisions : int
        Pooled collisions of its nearest node (:func:`nearest_node`).

    Returns
    -------
    list of Point
        One or more points.
    """
    total = HELD_OUT_FACTOR * int(node_collisions)
    parts = max(1, math.ceil(total / POINT_MAX))
    each = -(-total // parts)  # integers: exact, so keys are stable
    return [node_point(scene, each, j) for j in range(parts)]


# --- the atlas file -----------------------------------------------------------------------------

def _grid_array(pooled: dict, field: Callable, fill_alpha_1: float, masses=MASS_RATIOS,
                inertias=INERTIAS) -> np.ndarray:
    """An array over the grid (ALPHA_AXIS, masses, inertias) of ``field(Pooled)`` (NaN where
    missing), alpha = 1 filled."""
    out = np.full((len(ALPHA_AXIS), len(masses), len(inertias)), np.nan)
    out[-1] = fill_alpha_1
    for scene, p in pooled.items():
        if p is not None and scene.restitution in ALPHAS and scene.mass_ratio in masses and scene.inertia in inertias:
            out[ALPHAS.index(scene.restitution), masses.index(scene.mass_ratio), inertias.index(scene.inertia)] = field(p)
    return out


def _grid_nodes(pooled: dict, masses=MASS_RATIOS, inertias=INERTIAS) -> dict:
    """The node arrays of one grid (:func:`_grid_array` of each field)."""
    fields = {"gamma_T": (lambda p: p.gamma_T.value, 1.0), "gamma_T_err": (lambda p: p.gamma_T.error, 0.0),
              "gamma_R": (lambda p: p.gamma_R.value, 1.0), "gamma_R_err": (lambda p: p.gamma_R.error, 0.0),
              "collisions": (lambda p: p.collisions, 0.0), "points": (lambda p: p.points, 0.0)}
    return {k: _grid_array(pooled, f, fill, masses, inertias) for k, (f, fill) in fields.items()}


def _grid_record(record: dict) -> dict:
    """The part of an atlas record that describes one grid (a refinement's record)."""
    return {k: record[k] for k in ("axes", "shape", "nodes", "theory", "complete")}


def _nested(a: np.ndarray):
    """An array as nested lists, NaN as None."""
    return [[[None if not math.isfinite(v) else float(v) for v in row] for row in plane] for plane in a]


def _record(axes, nodes: dict, theory_T: np.ndarray, theory_R: np.ndarray, held_out, provenance: dict) -> dict:
    """The atlas record of axes, node arrays and the theory at the nodes (the file's one layout)."""
    return {
        "format": FORMAT[0], "format_version": FORMAT[1],
        "quantity": "the encounter limit (needlebath.dsmc.run(..., operator='encounter')), the exact dilute "
                    "limit; gamma_T = <M v^2>/(2T), gamma_R = <I omega^2>/T",
        "axes": {k: [float(x) for x in ax] for k, ax in zip(_AXIS_NAMES, axes)},
        "shape": list(np.shape(nodes["gamma_T"])),
        "nodes": {k: _nested(v) for k, v in nodes.items()},
        "theory": {"gamma_T": _nested(theory_T), "gamma_R": _nested(theory_R)},
        "complete": bool(np.all(np.isfinite(nodes["gamma_T"]) & np.isfinite(nodes["gamma_R"]))),
        "held_out": held_out,
        "provenance": provenance,
    }


def assemble(pooled: dict, held_out: list | None = None, provenance: dict | None = None) -> dict:
    """The atlas record (the content of ``atlas.json``) from pooled node values.

    Parameters
    ----------
    pooled : dict
        Node scene -> :class:`Pooled` (None, or absent, for a node without a usable result:
        its values are null).
    held_out : list, optional
        ``(scene, Pooled)`` pairs of held-out scenes; with a complete atlas, the interpolation
        error at them is measured (:func:`held_out_error`).
    provenance : dict, optional
        Stored as the record's ``provenance``.

    Returns
    -------
    dict
        ``format``, ``format_version``, ``axes`` (``alpha``, ``log10_mass_ratio``,
        ``log10_inertia``), ``shape``, ``nodes`` (``gamma_T``, ``gamma_T_err``, ``gamma_R``,
        ``gamma_R_err``, ``collisions``, ``points``: nested lists indexed [alpha][m/M][I], null
        where missing; alpha = 1 holds 1, 1 with error 0), ``theory`` (``gamma_T``, ``gamma_R``
        at the nodes, :func:`needlebath.theory.solve_grid`), ``complete``, ``held_out`` (null or
        :func:`held_out_error`'s record) and ``provenance``.
    """
    from needlebath import theory
    grids = []
    for masses, inertias in ((MASS_RATIOS, INERTIAS), (REFINED_MASS_RATIOS, REFINED_INERTIAS)):
        a, m, i = np.meshgrid(ALPHA_AXIS, masses, inertias, indexing="ij")
        th = theory.solve_grid(a, m, i)
        axes = (ALPHA_AXIS, np.log10(masses), np.log10(inertias))
        grids.append(_record(axes, _grid_nodes(pooled, masses, inertias), th["gamma_T"], th["gamma_R"], None,
                             provenance or {}))
    rec = grids[0]
    rec["refinement"] = _grid_record(grids[1])
    rec["complete"] = bool(grids[0]["complete"] and grids[1]["complete"])
    if held_out and rec["complete"]:
        rec["held_out"] = held_out_error(Atlas.from_dict(rec), held_out)
    return rec


def excess_relative(rel, s) -> float:
    """The extra relative error e that the differences need beyond their error bars.

    The root e >= 0 of mean(rel^2 / (s^2 + e^2)) = 1: with e added in quadrature to each error
    bar the differences have reduced chi-square one (the "extra variance" of a meta-analysis;
    a mean of rel^2 - s^2 instead lets the scenes with the largest error bars hide a systematic
    error at the precise ones). 0 when the error bars already explain the differences
    (mean(rel^2 / s^2) <= 1). The left side falls with e, so bisection finds the root.

    Parameters
    ----------
    rel : array_like
        Relative differences (atlas / run - 1).
    s : array_like
        Their combined relative error bars (1 sigma), positive.

    Returns
    -------
    float
        e, relative (dimensionless).
    """
    rel2, s2 = np.asarray(rel, dtype=float) ** 2, np.asarray(s, dtype=float) ** 2
    if len(rel2) == 0 or np.mean(rel2 / s2) <= 1.0:
        return 0.0
    lo, hi = 0.0, float(np.sqrt(np.max(rel2)))  # at e = max abs(rel) every term is below one
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.mean(rel2 / (s2 + mid * mid)) > 1.0 else (lo, mid)
    return float(0.5 * (lo + hi))


def held_out_error(atlas: "Atlas", held_out: list) -> dict:
    """The interpolation error at held-out scenes, in combined error bars and relative.

    For each scene and gamma: z = (atlas - measured) / sqrt(node_err^2 + measured_err^2) (the
    atlas' interpolated node error, :class:`AtlasValues`) and rel = atlas / measured - 1. The
    summary per gamma gives the rms and largest abs(z), the fractions within 2 and 3, the rms and
    largest abs(rel), and ``excess_relative`` (:func:`excess_relative`): the relative error e
    that, added in quadrature to every scene's combined relative error bar s, makes the mean
    of rel^2 / (s^2 + e^2) one, the part of the differences that the error bars do not
    explain, the estimate of the interpolation error.

    Parameters
    ----------
    atlas : Atlas
        A complete atlas.
    held_out : list
        ``(scene, Pooled)`` pairs (pairs whose Pooled is None are skipped).

    Returns
    -------
    dict
        ``scenes`` (one row per scene: scene, measured value and error, collisions, the atlas'
        value and error, z and rel, for each gamma) and ``summary`` (per gamma, plus ``count``).
    """
    pairs = [(s, p) for s, p in held_out if p is not None]
    rows, summary = [], {"count": len(pairs)}
    if not pairs:
        return {"scenes": rows, "summary": summary}
    alpha = np.array([s.restitution for s, _ in pairs])
    mass = np.array([s.mass_ratio for s, _ in pairs])
    inertia = np.array([s.inertia for s, _ in pairs])
    got = atlas.interpolate(alpha, mass, inertia)
    stats = {}
    for q in ("gamma_T", "gamma_R"):
        meas = np.array([getattr(p, q).value for _, p in pairs])
        merr = np.array([getattr(p, q).error for _, p in pairs])
        val, err = getattr(got, q), getattr(got, q + "_err")
        comb = np.hypot(err, merr)
        stats[q] = dict(value=val, err=err, meas=meas, merr=merr, z=(val - meas) / comb, rel=val / meas - 1.0,
                        s=comb / meas)
        z, rel = stats[q]["z"], stats[q]["rel"]
        summary[q] = {"rms_z": float(np.sqrt(np.mean(z ** 2))), "max_abs_z": float(np.max(np.abs(z))),
                      "within_2": float(np.mean(np.abs(z) <= 2)), "within_3": float(np.mean(np.abs(z) <= 3)),
                      "rms_relative": float(np.sqrt(np.mean(rel ** 2))), "max_abs_relative": float(np.max(np.abs(rel))),
                      "excess_relative": excess_relative(rel, stats[q]["s"])}
    for n, (s, p) in enumerate(pairs):
        row = {"scene": {"alpha": s.restitution, "mass_ratio": s.mass_ratio, "inertia": s.inertia},
               "collisions": p.collisions, "points": p.points}
        for q in ("gamma_T", "gamma_R"):
            st = stats[q]
            row[q] = float(st["meas"][n])
            row[q + "_err"] = float(st["merr"][n])
            row["atlas_" + q] = float(st["value"][n])
            row["atlas_" + q + "_err"] = float(st["err"][n])
            row["z_" + q] = float(st["z"][n])
            row["relative_" + q] = float(st["rel"][n])
        rows.append(row)
    return {"scenes": rows, "summary": summary}


# --- the interpolation --------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class Atlas:
    """The tabulated encounter limit and its interpolation over (alpha, log10 m/M, log10 I).

    The interpolated quantity is the ratio limit / theory of each gamma, a tensor-product cubic
    spline with not-a-knot ends (:class:`needlebath.validation.spline.TensorSpline`, the spline
    of ``scipy.interpolate.RegularGridInterpolator(..., method="cubic")``) when every axis has at
    least 4 nodes, else linear; the value is that ratio times :func:`needlebath.theory.solve_grid`
    at the query. A query on a node returns the node's stored value exactly. The nodes' error
    bars are interpolated linearly, relative to the value.

    A ``refinement`` is a second, finer grid over part of the range (the light needles,
    :data:`REFINED_MASS_RATIOS`, with the I midpoints :data:`REFINED_INERTIAS`), its nodes
    including the base grid's there. At log10 m/M >= its first m/M node x0 the refinement's
    spline answers; below, over one base step in m/M (down to x0 - :data:`TAPER`), the base
    spline answers plus the refinement's correction at x0, R_fine - R_base at (alpha, x0, I),
    times a smoothstep weight from 1 at x0 to 0 at x0 - TAPER: the interpolant is continuous and
    still exact at every node of both grids.

    Parameters
    ----------
    alpha : numpy.ndarray
        The alpha axis, shape (na,), increasing, from 0 to 1.
    log10_mass_ratio : numpy.ndarray
        The log10 m/M axis, shape (nm,), increasing.
    log10_inertia : numpy.ndarray
        The log10 I/(M L^2) axis, shape (ni,), increasing.
    gamma_T, gamma_R : numpy.ndarray
        The nodes' values, shape (na, nm, ni), all finite.
    gamma_T_err, gamma_R_err : numpy.ndarray
        Their 1-sigma error bars, shape (na, nm, ni).
    collisions : numpy.ndarray
        Pooled collisions per node, shape (na, nm, ni).
    theory_gamma_T, theory_gamma_R : numpy.ndarray
        The theory at the nodes, shape (na, nm, ni).
    held_out : dict or None
        The measured interpolation error (:func:`held_out_error`), if any.
    provenance : dict
        How the atlas was made (version, seed, command, CPU seconds, collapse model, ...).
    refinement : Atlas or None
        The finer grid over the light needles (an atlas without held-out scenes, provenance
        or refinement of its own), or None.

    Attributes
    ----------
    method : str
        The interpolation of the ratios: ``cubic`` or ``linear``.
    """

    alpha: np.ndarray
    log10_mass_ratio: np.ndarray
    log10_inertia: np.ndarray
    gamma_T: np.ndarray
    gamma_R: np.ndarray
    gamma_T_err: np.ndarray
    gamma_R_err: np.ndarray
    collisions: np.ndarray
    theory_gamma_T: np.ndarray
    theory_gamma_R: np.ndarray
    held_out: dict | None = None
    provenance: dict = dataclasses.field(default_factory=dict)
    refinement: "Atlas | None" = None

    def __post_init__(self):
        axes = (self.alpha, self.log10_mass_ratio, self.log10_inertia)
        shape = tuple(len(a) for a in axes)
        for name in ("alpha", "log10_mass_ratio", "log10_inertia", "gamma_T", "gamma_R", "gamma_T_err",
                     "gamma_R_err", "collisions", "theory_gamma_T", "theory_gamma_R"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
            if name not in _AXIS_NAMES and a.shape != shape:
                raise InputError(f"atlas {name} has shape {a.shape}, the axes {shape}")
        axes = (self.alpha, self.log10_mass_ratio, self.log10_inertia)
        for name, a in zip(_AXIS_NAMES, axes):
            if a.ndim != 1 or len(a) < 2 or np.any(np.diff(a) <= 0) or not np.all(np.isfinite(a)):
                raise InputError(f"atlas axis {name} must be at least two increasing finite numbers")
        missing = int(np.sum(~np.isfinite(self.gamma_T) | ~np.isfinite(self.gamma_R)))
        if missing:
            raise InputError(f"the atlas is incomplete: {missing} of {self.gamma_T.size} nodes have no value")
        ratio = np.stack([self.gamma_T / self.theory_gamma_T, self.gamma_R / self.theory_gamma_R], axis=-1)
        rel = np.stack([self.gamma_T_err / self.gamma_T, self.gamma_R_err / self.gamma_R], axis=-1)
        method = "cubic" if min(shape) >= 4 else "linear"
        object.__setattr__(self, "method", method)
        object.__setattr__(self, "_ratio", TensorSpline(axes, ratio, degree=3 if method == "cubic" else 1))
        object.__setattr__(self, "_rel", TensorSpline(axes, rel, degree=1))
        r = self.refinement
        if r is not None:
            if not isinstance(r, Atlas) or r.refinement is not None:
                raise InputError("an atlas refinement must be an atlas without a refinement of its own")
            if (r.log10_mass_ratio[0] < self.log10_mass_ratio[0] or r.log10_mass_ratio[-1] > self.log10_mass_ratio[-1]
                    or r.log10_mass_ratio[0] - TAPER < self.log10_mass_ratio[0] - _ON_NODE
                    or not np.array_equal(r.alpha, self.alpha)
                    or not np.array_equal(r.log10_inertia[[0, -1]], self.log10_inertia[[0, -1]])):
                raise InputError("the atlas refinement must span the base atlas' alpha and I range and lie "
                                 f"inside its m/M range, {TAPER} decades above its lowest m/M")

    @classmethod
    def from_dict(cls, record: dict) -> "Atlas":
        """The atlas of an atlas record (:func:`assemble`, the content of ``atlas.json``).

        Parameters
        ----------
        record : dict
            The record.

        Returns
        -------
        Atlas
            The atlas.

        Raises
        ------
        InputError
            For a record of another format or version, or an incomplete atlas.
        """
        if not isinstance(record, dict) or record.get("format") != FORMAT[0]:
            raise InputError(f"not a needlebath atlas (format {FORMAT[0]!r} expected)")
        if record.get("format_version") not in _READ_VERSIONS:
            raise InputError(f"atlas format version {record.get('format_version')!r} is not one of "
                             f"{', '.join(map(str, _READ_VERSIONS))}")
        arr = lambda x: np.array([[[np.nan if v is None else v for v in row] for row in plane] for plane in x],
                                 dtype=float)
        def grid(rec, **extra):
            nodes, th = rec["nodes"], rec["theory"]
            return cls(*(np.array(rec["axes"][k], dtype=float) for k in _AXIS_NAMES),
                       arr(nodes["gamma_T"]), arr(nodes["gamma_R"]), arr(nodes["gamma_T_err"]),
                       arr(nodes["gamma_R_err"]), arr(nodes["collisions"]), arr(th["gamma_T"]), arr(th["gamma_R"]),
                       **extra)
        refined = record.get("refinement")
        return grid(record, held_out=record.get("held_out"), provenance=dict(record.get("provenance") or {}),
                    refinement=grid(refined) if refined else None)

    @classmethod
    def load(cls, path) -> "Atlas":
        """Read an atlas file (``atlas.json``).

        Parameters
        ----------
        path : str or os.PathLike
            The file.

        Returns
        -------
        Atlas
            The atlas.

        Raises
        ------
        InputError
            When the file cannot be read or is not a complete atlas.
        """
        try:
            record = json.loads(Path(path).read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputError(f"cannot read the atlas {path}: {exc.strerror or exc}") from None
        except ValueError:
            raise InputError(f"the atlas {path} is not JSON") from None
        return cls.from_dict(record)

    def coordinates(self, restitution, mass_ratio, inertia) -> np.ndarray:
        """The atlas coordinates (alpha, log10 m/M, log10 I) of broadcast queries, checked.

        Parameters
        ----------
        restitution : array_like
            alpha, within the alpha axis (0 to 1).
        mass_ratio : array_like
            m/M, within the atlas' range.
        inertia : array_like
            I/(M L^2), within the atlas' range.

        Returns
        -------
        numpy.ndarray
            Shape (..., 3), the broadcast query shape then the three coordinates.

        Raises
        ------
        InputError
            For a non-finite or non-positive value, or one outside the atlas' range, naming it.
        """
        a, m, i = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (restitution, mass_ratio, inertia)))
        for name, x in (("restitution alpha", a), ("mass ratio m/M", m), ("inertia I/(M L^2)", i)):
            if not np.all(np.isfinite(x)):
                raise InputError(f"{name} must be finite numbers")
        for name, x in (("mass ratio m/M", m), ("inertia I/(M L^2)", i)):
            if np.any(x <= 0):
                raise InputError(f"{name} must be positive, got {float(x[x <= 0].flat[0])!r}")
        coords = np.stack([a, np.log10(m), np.log10(i)], axis=-1)
        for n, (name, axis, unlog) in enumerate((("restitution alpha", self.alpha, False),
                                                 ("mass ratio m/M", self.log10_mass_ratio, True),
                                                 ("inertia I/(M L^2)", self.log10_inertia, True))):
            c = coords[..., n]
            bad = (c < axis[0] - _ON_NODE) | (c > axis[-1] + _ON_NODE)
            if np.any(bad):
                lo, hi = (10 ** axis[0], 10 ** axis[-1]) if unlog else (axis[0], axis[-1])
                value = float((10 ** c[bad] if unlog else c[bad]).flat[0])
                raise InputError(f"{name} = {value:.6g} is outside the atlas range [{lo:.6g}, {hi:.6g}]"
                                 + (f" ({int(bad.sum())} of {bad.size} queries)" if bad.size > 1 else ""))
            coords[..., n] = np.clip(c, axis[0], axis[-1])
        return coords

    def interpolate(self, restitution, mass_ratio=1.0, inertia=1.0 / 12.0) -> AtlasValues:
        """The encounter limit's gamma_T, gamma_R and the nodes' error bars at any needles in range.

        gamma = R(alpha, log10 m/M, log10 I) * gamma_theory(alpha, m/M, I), R the spline of the
        nodes' ratios limit / theory; on a node (to 1e-12 in the coordinates) the node's stored
        value itself. Vectorised over broadcast inputs.

        Parameters
        ----------
        restitution : array_like
            alpha in [0, 1].
        mass_ratio : array_like
            m/M, bath point mass over needle mass, within the atlas range.
        inertia : array_like
            I/(M L^2), within the atlas range.

        Returns
        -------
        AtlasValues
            Arrays of the broadcast shape of the inputs (0-d for scalars).

        Raises
        ------
        InputError
            For a query outside the atlas range, or not a finite number.
        """
        from needlebath import theory
        coords = self.coordinates(restitution, mass_ratio, inertia)
        shape = coords.shape[:-1]
        flat = coords.reshape(-1, 3)
        ratio, rel = self._ratios(flat)
        th = theory.solve_grid(flat[:, 0], 10 ** flat[:, 1], 10 ** flat[:, 2])
        g_T, g_R = ratio[:, 0] * th["gamma_T"], ratio[:, 1] * th["gamma_R"]
        for grid in (self, self.refinement):  # a node's own value, on either grid
            if grid is not None:
                grid._on_nodes(flat, g_T, g_R, rel)
        err_T, err_R = rel[:, 0] * np.abs(g_T), rel[:, 1] * np.abs(g_R)
        return AtlasValues(g_T.reshape(shape), g_R.reshape(shape), err_T.reshape(shape), err_R.reshape(shape))

    def _ratios(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The interpolated ratios limit / theory and the relative node errors at coordinates (m, 3)."""
        r = self.refinement
        if r is None:
            return self._ratio(flat), self._rel(flat)
        x0 = r.log10_mass_ratio[0]
        fine = flat[:, 1] >= x0
        ratio, rel = np.empty((len(flat), 2)), np.empty((len(flat), 2))
        for grid, where in ((r, fine), (self, ~fine)):  # each query on one grid's splines only
            if np.any(where):
                ratio[where], rel[where] = grid._ratio(flat[where]), grid._rel(flat[where])
        taper = ~fine & (flat[:, 1] > x0 - TAPER)
        if np.any(taper):
            edge = flat[taper].copy()
            edge[:, 1] = x0
            u = (flat[taper, 1] - (x0 - TAPER)) / TAPER
            weight = u * u * (3.0 - 2.0 * u)  # smoothstep: 0 at x0 - TAPER, 1 at x0
            ratio[taper] += weight[:, None] * (r._ratio(edge) - self._ratio(edge))
        return ratio, rel

    def _on_nodes(self, flat: np.ndarray, g_T: np.ndarray, g_R: np.ndarray, rel: np.ndarray) -> None:
        """Put this grid's stored values (and relative errors) at the queries that are its nodes."""
        index, on = [], np.ones(len(flat), dtype=bool)
        for n, axis in enumerate((self.alpha, self.log10_mass_ratio, self.log10_inertia)):
            j = np.clip(np.searchsorted(axis, flat[:, n]), 1, len(axis) - 1)
            j = np.where(np.abs(axis[j - 1] - flat[:, n]) <= np.abs(axis[j] - flat[:, n]), j - 1, j)
            on &= np.abs(axis[j] - flat[:, n]) <= _ON_NODE
            index.append(j)
        if np.any(on):
            at = tuple(ix[on] for ix in index)
            g_T[on], g_R[on] = self.gamma_T[at], self.gamma_R[at]
            rel[on] = np.stack([self.gamma_T_err[at] / self.gamma_T[at], self.gamma_R_err[at] / self.gamma_R[at]], -1)

    def to_dict(self) -> dict:
        """The atlas record (the format of ``atlas.json``, :func:`assemble`).

        Returns
        -------
        dict
            The record; :meth:`from_dict` reads it back.
        """
        nodes = {"gamma_T": self.gamma_T, "gamma_T_err": self.gamma_T_err, "gamma_R": self.gamma_R,
                 "gamma_R_err": self.gamma_R_err, "collisions": self.collisions}
        rec = _record((self.alpha, self.log10_mass_ratio, self.log10_inertia), nodes, self.theory_gamma_T,
                      self.theory_gamma_R, self.held_out, self.provenance)
        if self.refinement is not None:
            rec["refinement"] = _grid_record(self.refinement.to_dict())
        return rec


def interpolation_cost(atlas: Atlas, scenes: int = 10**4, seed: int = 0, repeats: int = 20) -> dict:
    """CPU seconds of one :meth:`Atlas.interpolate` call for one scene and for ``scenes`` scenes.

    Parameters
    ----------
    atlas : Atlas
        The atlas.
    scenes : int
        Scenes of the vectorised call, drawn uniformly over the atlas' coordinates.
    seed : int
        Seed of the draw.
    repeats : int
        Calls timed for one scene (the median is kept).

    Returns
    -------
    dict
        ``one_scene_cpu_seconds`` (median over ``repeats`` calls), ``scenes`` and
        ``many_scenes_cpu_seconds`` (one call), ``per_scene_cpu_seconds``.
    """
    rng = np.random.default_rng(seed)
    axes = (atlas.alpha, atlas.log10_mass_ratio, atlas.log10_inertia)
    c = np.stack([ax[0] + (ax[-1] - ax[0]) * rng.random(scenes) for ax in axes], axis=-1)
    a, m, i = c[:, 0], 10 ** c[:, 1], 10 ** c[:, 2]
    one = []
    for n in range(repeats):
        t0 = time.process_time()
        atlas.interpolate(a[n % scenes], m[n % scenes], i[n % scenes])
        one.append(time.process_time() - t0)
    t0 = time.process_time()
    atlas.interpolate(a, m, i)
    many = time.process_time() - t0
    return {"one_scene_cpu_seconds": float(np.median(one)), "scenes": int(scenes),
            "many_scenes_cpu_seconds": float(many), "per_scene_cpu_seconds": float(many / scenes)}


# --- the build ----------------------------------------------------------------------------------

def _pass_budget(number: int, kind: str, points: list, records: list[dict]) -> dict:
    done = [r for r in records if r is not None]
    return {"pass": number, "kind": kind, "points": len(points), "finished": len(done),
            "collisions": int(sum(p.opts["collisions"] for p in points)),
            "cpu_seconds": float(sum(float(r.get("cpu_seconds") or 0.0) for r in done)),
            "compile_seconds": float(sum(float(r.get("compile_seconds") or 0.0) for r in done))}


class _Offset:
    """A progress reporter over several passes: points of the passes before counted as done."""

    def __init__(self, progress):
        self.progress, self.before = progress, 0

    def points(self, done, total):
        if hasattr(self.progress, "points"):
            self.progress.points(self.before + done, self.before + total)
        else:
            self.progress(done / total if total else 1.0)


def build(out_dir, seed: int = 0, workers: int = 2, scheduler: str | None = None, passes: int = DEFAULT_PASSES,
          held_out: bool = True, progress=None, command: str | None = None,
          log: Callable[[str], None] | None = None) -> dict:
    """Compute the atlas resumably into ``out_dir/points.jsonl`` and write ``out_dir/atlas.json``.

    Runs pass 0 and up to ``passes - 1`` top-up passes (fewer when every node is within
    :data:`TARGET`), then, with ``held_out``, the held-out scenes sized from the final node
    budgets. Every finished point is appended to ``points.jsonl`` at once; a rerun into the same
    directory reads them back and computes only what is missing. ``atlas.json`` is written from
    what is finished, also when the build is interrupted.

    Parameters
    ----------
    out_dir : str or os.PathLike
        Output directory (created if needed).
    seed : int
        Root seed; every point's seed derives from it and the point.
    workers : int
        Local worker processes (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask distributed scheduler to run the points on.
    passes : int
        Passes at most, pass 0 included (1: pass 0 only).
    held_out : bool
        Whether to run the held-out scenes and measure the interpolation error.
    progress : callable or needlebath.cli.progress.Progress, optional
        Told the points done over the passes run so far.
    command : str, optional
        The command line stored in the provenance (default: the ``needlebath atlas`` command
        that rebuilds this atlas).
    log : callable, optional
        Called with one line of text per pass.

    Returns
    -------
    dict
        The atlas record written to ``atlas.json`` (:func:`assemble`).

    Raises
    ------
    InputError
        For bad arguments, an output that cannot be written, or one another process is writing.
    """
    from needlebath.validation.executors import load_results, output_lock, run_points
    from needlebath.validation.points import point_key
    seed = check_seed(seed)
    if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)) or not passes >= 1:
        raise InputError(f"passes must be a whole number >= 1, got {passes!r}")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output directory {out}: {exc.strerror or exc}") from None
    if not out.is_dir():
        raise InputError(f"--out {out} is not a directory")
    results = out / "points.jsonl"
    if command is None:
        command = " ".join(["needlebath atlas --out", shlex.quote(str(out)), f"--seed {seed}", f"--passes {passes}"]
                           + ([] if held_out else ["--no-held-out"]))
    say = log or (lambda _msg: None)
    reporter = _Offset(progress) if progress is not None else None
    scenes = node_scenes()
    runs: list[tuple[str, list]] = []  # (kind, points) of each pass begun
    ended: dict[int, list] = {}  # pass number -> its records, for the passes that ended
    t0 = time.time()

    def run(kind, points):
        # Cheapest first (a stable sort: pass 0's order is kept): an interrupted pass then leaves
        # the most nodes finished. The order changes no key and no seed.
        points = sorted(points, key=lambda p: p.opts["collisions"])
        runs.append((kind, points))
        recs = run_points(points, seed, workers=workers, scheduler=scheduler, results=results, progress=reporter)
        ended[len(runs) - 1] = recs
        if reporter is not None:
            reporter.before += len(points)
        return recs

    def finished_records():
        """Records of every point begun: those a pass returned, else those already in the file."""
        done = load_results(results)
        got = []
        for n, (_, points) in enumerate(runs):
            if n in ended:
                got.append(ended[n])
            else:
                got.append([done.get(f"{seed}|{point_key(p)}") for p in points])
        return got

    def pooled_nodes(upto):
        by_scene = {s: [] for s in scenes}
        for (kind, points), recs in zip(runs[:upto], finished_records()[:upto]):
            if kind == "held-out":
                continue
            for p, r in zip(points, recs):
                if r is not None:
                    by_scene[p.scene].append(r)
        return {s: pool(rs) for s, rs in by_scene.items()}

    if workers > 1 and scheduler is None and _is_real_encounter():
        from needlebath.validation.suite import _warm_one
        _warm_one("encounter", say)  # compile once, before the pool forks
    with output_lock(results, what=f"--out {out}"):
        try:
            recs = run("pass", pass0_points())
            say(f"pass 0: {len(recs)} nodes at {PASS0_COLLISIONS:.0e} collisions")
            for k in range(1, passes):
                points = topup_points(pooled_nodes(len(runs)), k)
                if not points:
                    break
                run("pass", points)
                say(f"pass {k}: {len(points)} nodes topped up, {sum(p.opts['collisions'] for p in points):.3g} "
                    f"collisions")
            if held_out:
                # sized from the nodes after pass HELD_OUT_SIZING_PASS at most, so that later
                # top-ups of the nodes do not change (and recompute) the held-out scenes
                nodes = pooled_nodes(min(len(runs), HELD_OUT_SIZING_PASS + 1))
                points = []
                for s in _held_out():
                    near = nodes.get(nearest_node(s))
                    points += held_out_points(s, near.collisions if near else PASS0_COLLISIONS)
                run("held-out", points)
                say(f"held-out: {len(_held_out())} scenes, {len(points)} points")
        finally:
            record = _write(out, seed, command, runs, finished_records(), pooled_nodes, time.time() - t0)
    return record


def _is_real_encounter() -> bool:
    """Whether the dsmc points run the package's own encounter DSMC (not a registered stand-in)."""
    from needlebath.validation import points as registry
    return registry._ADAPTERS.get(("dsmc", "steady")) is registry._dsmc_steady


def _write(out: Path, seed: int, command: str, runs: list, records: list, pooled_nodes, wall: float) -> dict:
    """Assemble the atlas from the records of the passes begun and write ``out/atlas.json``."""
    nodes = pooled_nodes(len(runs))
    held = None
    for (kind, points), recs in zip(runs, records):
        if kind == "held-out":
            by_scene = {}
            for p, r in zip(points, recs):
                by_scene.setdefault(p.scene, []).append(r)
            rank = {s: j for j, s in enumerate(_held_out())}  # the draw's order, whatever the run's
            held = [(s, pool([r for r in rs if r is not None]))
                    for s, rs in sorted(by_scene.items(), key=lambda kv: rank.get(kv[0], len(rank)))]
    flat = [r for recs in records for r in recs if r is not None]
    budgets = [_pass_budget(n, kind, points, recs) for n, ((kind, points), recs) in enumerate(zip(runs, records))]
    models = sorted({str((r.get("parameters") or {}).get("collapse")) for r in flat
                     if (r.get("parameters") or {}).get("collapse") is not None})
    snaps = sorted({(r.get("parameters") or {}).get("snap_speed") for r in flat
                    if (r.get("parameters") or {}).get("snap_speed") is not None})
    above = [{"alpha": s.restitution, "mass_ratio": s.mass_ratio, "inertia": s.inertia,
              "relative_error": relative_error(p), "collisions": p.collisions}
             for s, p in nodes.items() if p is not None and relative_error(p) > TARGET]
    failed = [{"alpha": s.restitution, "mass_ratio": s.mass_ratio, "inertia": s.inertia}
              for s, p in nodes.items() if p is None]
    provenance = {
        "version": VERSION, "seed": seed, "command": command,
        "cpu_seconds": float(sum(float(r.get("cpu_seconds") or 0.0) for r in flat)),
        "compile_seconds": float(sum(float(r.get("compile_seconds") or 0.0) for r in flat)),
        "wall_seconds_this_build": float(wall),
        "collapse_model": models[0] if len(models) == 1 else (models or "slide (the encounter operator's default)"),
        "snap_speed": snaps[0] if len(snaps) == 1 else snaps,
        "operator": "encounter", "density": DENSITY, "replicas": REPLICAS,
        "pass0_collisions": PASS0_COLLISIONS, "target": TARGET, "reach": REACH, "min_topup": MIN_TOPUP,
        "point_max": POINT_MAX, "held_out_seed": HELD_OUT_SEED, "held_out_factor": HELD_OUT_FACTOR,
        "passes": [b for b in budgets if b["kind"] == "pass"],
        "held_out_budget": next((b for b in budgets if b["kind"] == "held-out"), None),
        "above_target": above, "failed_nodes": failed,
        "errors": [{"point": r.get("point"), "message": r.get("message")} for r in flat
                   if r.get("status") not in ("ok", "failed")],
    }
    record = jsonable(assemble(nodes, held, provenance))
    if record["complete"]:
        with contextlib.suppress(Exception):
            record["provenance"]["interpolation_cost"] = interpolation_cost(Atlas.from_dict(record))
    path = out / "atlas.json"
    tmp = out / ".atlas.json.tmp"
    try:
        tmp.write_text(json.dumps(record, indent=1, allow_nan=False) + "\n", encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return record
