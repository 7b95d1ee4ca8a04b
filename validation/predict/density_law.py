"""The builder of the density law: the encounter limit and the MD at :data:`BUILD_DENSITIES`
at each needle, the slope a of gamma(n) = gamma(0) + a n fitted per needle, written as a
:class:`~needlebath.validation.predict.tables.DensityLaw` that predict reads.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from needlebath.limits import check_seed
from needlebath.result import VERSION, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation.predict.choice import MD_REPLICAS, _run_point
from needlebath.validation.predict.tables import _Q, ENCOUNTER_REPLICAS, MAX_DENSITY, DensityLaw

__all__ = ["DENSITY_LAW_NEEDLES", "BUILD_DENSITIES", "density_law_points", "density_law_from_records",
           "build_density_law"]

#: The builder's default needles (alpha, m/M, I/(M L^2)): a coarse grid around the four measured ones.
DENSITY_LAW_NEEDLES = tuple((a, m, 1.0 / 12.0) for a in (0.1, 0.5, 0.9) for m in (0.1, 1.0, 10.0))
#: Densities n L^2 the builder runs the MD at (the encounter limit enters as n = 0).
BUILD_DENSITIES = (0.1, 0.3)


def density_law_points(needles, md_collisions: int, limit_collisions: int) -> list:
    """The points that measure the density law at needles: the encounter limit and the MD at
    :data:`BUILD_DENSITIES`.

    Parameters
    ----------
    needles : sequence of (alpha, m/M, I/(M L^2))
        The needles.
    md_collisions : int
        Collisions of each MD point.
    limit_collisions : int
        Collisions of each encounter-limit point.

    Returns
    -------
    list of Point
        Per needle: the limit, then one MD point per density.
    """
    out = []
    for al, m, i in needles:
        s = Scene(restitution=float(al), mass_ratio=float(m), inertia=float(i))
        out.append(_run_point("encounter", s, limit_collisions, 0))
        for n in BUILD_DENSITIES:
            out.append(_run_point("md", Scene(restitution=float(al), mass_ratio=float(m), inertia=float(i),
                                              density=float(n)), md_collisions, 0))
    return out


def _fit_slope(ns, ys, es):
    """Weighted least squares of y = y0 + a n: (a, err a)."""
    w = 1.0 / np.asarray(es, dtype=float) ** 2
    X = np.stack([np.ones(len(ns)), np.asarray(ns, dtype=float)], axis=-1)
    cov = np.linalg.inv(X.T @ (X * w[:, None]))
    beta = cov @ (X.T @ (w * np.asarray(ys, dtype=float)))
    return float(beta[1]), float(math.sqrt(cov[1, 1]))


def density_law_from_records(needles, records: list[dict], half_width: dict, provenance: dict | None = None) -> DensityLaw:
    """The density law of the builder's records (:func:`density_law_points`' order).

    Parameters
    ----------
    needles : sequence of (alpha, m/M, I/(M L^2))
        The needles, in the order of the points.
    records : list of dict
        The points' records, in order (1 + len(BUILD_DENSITIES) per needle).
    half_width : dict
        Each entry's cell: ``{"alpha", "log10_mass_ratio", "log10_inertia"}``.
    provenance : dict, optional
        Stored with the law.

    Returns
    -------
    DensityLaw
        One entry per needle whose records are all ``ok``.
    """
    per = 1 + len(BUILD_DENSITIES)
    entries = []
    for k, (al, m, i) in enumerate(needles):
        recs = records[k * per:(k + 1) * per]
        if any(r is None or r.get("status", "ok") != "ok" for r in recs):
            continue
        e = {"alpha": float(al), "mass_ratio": float(m), "inertia": float(i), "half_width": dict(half_width)}
        for q in _Q:
            a, err = _fit_slope((0.0,) + BUILD_DENSITIES, [r[q] for r in recs], [r[q + "_err"] for r in recs])
            e[q] = {"slope": a, "slope_err": err, "limit": recs[0][q], "limit_err": recs[0][q + "_err"]}
        entries.append(e)
    return DensityLaw(tuple(entries), MAX_DENSITY, provenance or {})


def build_density_law(out_dir, needles, *, md_collisions: int = 4 * 10**6, limit_collisions: int = 4 * 10**7,
                      half_width: dict | None = None, seed: int = 0, workers: int = 2, scheduler: str | None = None,
                      progress=None) -> DensityLaw:
    """Measure the density law at needles, resumably, into ``out_dir``.

    Runs :func:`density_law_points` through :func:`~needlebath.validation.executors.run_points`
    into ``out_dir/density_points.jsonl`` (a rerun computes only what is missing) and writes
    ``out_dir/density_law.json`` (:meth:`DensityLaw.to_dict`), which ``predict`` reads with
    ``density_law=PATH``.

    Parameters
    ----------
    out_dir : str or os.PathLike
        Output directory (created if needed).
    needles : sequence of (alpha, m/M, I/(M L^2))
        The needles.
    md_collisions : int
        Collisions of each MD point (default 4e6, as the measured law's n L^2 = 0.1 points).
    limit_collisions : int
        Collisions of each encounter-limit point (default 4e7).
    half_width : dict, optional
        Each entry's cell (default alpha 0.02, 0.05 decades in m/M and I).
    seed : int
        Root seed.
    workers : int
        Local worker processes.
    scheduler : str, optional
        Address of a Dask scheduler.
    progress : callable, optional
        Told the fraction of points done.

    Returns
    -------
    DensityLaw
        The law written.

    Raises
    ------
    InputError
        For an output that cannot be written.
    """
    from needlebath.validation.executors import run_points
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output directory {out}: {exc.strerror or exc}") from None
    needles = [tuple(float(x) for x in n) for n in needles]
    hw = half_width or {"alpha": 0.02, "log10_mass_ratio": 0.05, "log10_inertia": 0.05}
    points = density_law_points(needles, md_collisions, limit_collisions)
    recs = run_points(points, check_seed(seed), workers=workers, scheduler=scheduler,
                      results=out / "density_points.jsonl", progress=progress)
    law = density_law_from_records(needles, recs, hw, {
        "version": VERSION, "seed": seed, "md_collisions": md_collisions, "limit_collisions": limit_collisions,
        "densities": list(BUILD_DENSITIES), "md_replicas": MD_REPLICAS, "limit_replicas": ENCOUNTER_REPLICAS,
        "cpu_seconds": float(sum(float(r.get("cpu_seconds") or 0.0) for r in recs if r)),
        "fit": "weighted least squares of gamma = gamma(0) + a n, the limit as the point n = 0"})
    path = out / "density_law.json"
    try:
        path.write_text(json.dumps(jsonable(law.to_dict()), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return law
