"""Figs 2-4 of the paper: the stationary temperatures along the ladder, against alpha or m/M.

Every scene is computed by the four rungs (the MD near the dilute limit, at the budget's
``md_density``); the chart draws the values and, below them, each rung minus the rung
before it, which measures one approximation (:mod:`validation.ladder`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, encounter_point, md_point, theory_point
from needlebath.validation.ladder import (PAIRS, QUANTITIES, RUNG_LABEL, RUNGS, VERDICT_TITLES, attribute,
                                          attribution_text, compare, is_ok, scene_label, verdict_cells)
from needlebath.validation.points import rung
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study

ORDER = 10
SUMMARY = {}
#: Alphas of Fig. 2 whose contact DSMC also samples the distributions (Figs 5, 6 reuse them).
HISTOGRAM_ALPHAS = (0.5, 0.9)


def studies(b) -> list[Study]:
    """The points of Figs 2-4: every scene by the four rungs (theory, contact DSMC, encounter DSMC,
    and the MD at the budget's ``md_density``).

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        ``fig2`` (against alpha, M = m, I = 1/12; the contact DSMC also samples the
        distributions at :data:`HISTOGRAM_ALPHAS`), ``fig3`` (against alpha, I = 1/16) and
        ``fig4`` (against m/M, alpha = 0.9, I = 1/12).
    """
    out = []
    for name, inertia, fig in (("fig2", 1 / 12, 2), ("fig3", 1 / 16, 3)):
        pts = []
        for a in b.alphas:
            s = Scene(restitution=a, mass_ratio=1.0, inertia=inertia, density=1.0)
            hist = inertia == 1 / 12 and a in HISTOGRAM_ALPHAS
            pts += [theory_point(s), dsmc_point(s, b, histograms=hist or None), encounter_point(s, b),
                    md_point(dataclasses.replace(s, density=b.md_density), b)]
        out.append(Study(name, f"Fig. {fig}: gamma_T, gamma_R against alpha (M = m, I = 1/{12 if fig == 2 else 16})",
                         "alpha", tuple(pts), {"inertia": inertia, "mass_ratio": 1.0}))
    pts = []
    for m in b.mass_ratios:
        s = Scene(restitution=0.9, mass_ratio=m, inertia=1 / 12, density=1.0)
        pts += [theory_point(s), dsmc_point(s, b), encounter_point(s, b),
                md_point(dataclasses.replace(s, density=b.md_density), b)]
    out.append(Study("fig4", "Fig. 4: gamma_T, gamma_R against m/M (alpha = 0.9, I = 1/12)", "mass",
                     tuple(pts), {"restitution": 0.9, "inertia": 1 / 12}))
    return out


def theory_curve(x, restitution, mass_ratio, inertia):
    """The theory's gamma_T, gamma_R along a line of scenes (None if it cannot be solved there).

    Parameters
    ----------
    x : array_like
        The abscissa of each scene (what the chart draws them against).
    restitution, mass_ratio, inertia : array_like
        The scenes: alpha, m/M and I/(M L^2), one value per entry of ``x``.

    Returns
    -------
    dict or None
        ``{"x", "gamma_T", "gamma_R"}`` as float arrays (``theory.solve_grid``); None when
        ``theory.solve_grid`` raises (the chart then draws the theory's points alone).
    """
    try:
        from needlebath import theory
        g = theory.solve_grid(restitution=np.asarray(restitution, float), mass_ratio=np.asarray(mass_ratio, float),
                              inertia=np.asarray(inertia, float))
        return {"x": np.asarray(x, float), "gamma_T": np.asarray(g["gamma_T"], float),
                "gamma_R": np.asarray(g["gamma_R"], float)}
    except Exception:  # the points alone are drawn
        return None


def series(recs, xkey) -> dict:
    """x, gamma_T, gamma_R and their errors of the records that hold a result.

    Parameters
    ----------
    recs : iterable of dict or None
        Records.
    xkey : str
        The scene field on the x axis (``restitution`` or ``mass_ratio``).

    Returns
    -------
    dict
        ``{"x", "gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"}``: lists, a missing
        value or error as 0.
    """
    s = {"x": [], "gamma_T": [], "gamma_T_err": [], "gamma_R": [], "gamma_R_err": []}
    for r in recs:
        if not is_ok(r):
            continue
        s["x"].append(r["scene"][xkey])
        for q in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"):
            s[q].append(r.get(q) or 0.0)
    return s


def pair_series(groups, keys, xkey, quantity) -> dict:
    """Residual panel data: each neighbouring pair's difference in % of the lower rung.

    Parameters
    ----------
    groups : dict
        Scene key -> ``{"scene": scene dict, rung: record, ...}``.
    keys : sequence
        The scene keys in the order drawn.
    xkey : str
        The scene field on the x axis.
    quantity : str
        ``gamma_T`` or ``gamma_R``.

    Returns
    -------
    dict
        ``"<approximation>: <upper> − <lower>"`` -> ``{"x", "rel", "rel_err"}`` in % of the
        lower rung's value, for each pair of :data:`~needlebath.validation.ladder.PAIRS` with
        any scene where both rungs hold a result.
    """
    out = {}
    for hi, lo, name in PAIRS:
        s = {"x": [], "rel": [], "rel_err": []}
        for k in keys:
            a, b = groups[k].get(hi), groups[k].get(lo)
            if is_ok(a) and is_ok(b) and b[quantity]:
                diff, err, dev, rel = compare(a, b, quantity)
                s["x"].append(groups[k]["scene"][xkey])
                s["rel"].append(100 * rel)
                s["rel_err"].append(100 * err / abs(b[quantity]))
        if s["x"]:
            out[f"{name}: {RUNG_LABEL[hi]} − {RUNG_LABEL[lo]}"] = s
    return out


def ladder_numbers(groups, keys, xkey, curve) -> dict:
    """What a ladder chart draws: the theory curve, each simulated rung's series, the residuals.

    Parameters
    ----------
    groups : dict
        Scene key -> ``{"scene": scene dict, rung: record, ...}``.
    keys : sequence
        The scene keys in the order drawn.
    xkey : str
        The scene field on the x axis.
    curve : dict or None
        The dense theory curve (:func:`theory_curve`); None: the theory's points instead.

    Returns
    -------
    dict
        ``xkey``, ``theory`` (the curve), ``series`` (rung label -> :func:`series`) and
        ``residuals`` (quantity -> :func:`pair_series`).
    """
    rungs = {}
    for r in ("dsmc", "encounter", "md"):
        s = series([groups[k].get(r) for k in keys], xkey)
        if s["x"]:
            rungs[RUNG_LABEL[r]] = s
    if curve is None:
        th = [groups[k].get("theory") for k in keys]
        curve = {"x": [r["scene"][xkey] for r in th if is_ok(r)], "gamma_T": [r["gamma_T"] for r in th if is_ok(r)],
                 "gamma_R": [r["gamma_R"] for r in th if is_ok(r)]}
    return {"xkey": xkey, "theory": curve, "series": rungs,
            "residuals": {q: pair_series(groups, keys, xkey, q) for q, _ in QUANTITIES}}


def ladder_figure(filename, title, caption, chart, xlabel, xlog) -> Figure:
    """Values on top, the three neighbouring pairs' residuals below (one panel per quantity).

    Parameters
    ----------
    filename : str
        The figure's file name in the report.
    title : str
        The top panel's title.
    caption : str
        The figure's caption.
    chart : dict
        What it draws (:func:`ladder_numbers`).
    xlabel : str
        The x axes' label.
    xlog : bool
        Whether the x axes are logarithmic.

    Returns
    -------
    Figure
        The PNG figure with its caption (:class:`validation.report.Figure`).
    """
    fig, axes = charts.new_figure(3, 1, height_ratios=(3, 1.4, 1.4), size=(6.8, 9.0))
    charts.temperatures(chart["xkey"], chart["theory"], chart["series"], xlabel=xlabel, xlog=xlog, ax=axes[0, 0],
                        title=title)
    for i, (q, _) in enumerate(QUANTITIES):
        charts.ladder_residuals(chart["residuals"][q], quantity=q, xlabel=xlabel, xlog=xlog, ax=axes[i + 1, 0],
                                legend=i == 0)
    return Figure(filename, charts.png_bytes(fig), caption)


def analyse(st, get) -> Analysis:
    """Each scene's records along the ladder: the chart's numbers, the verdict rows, and each
    scene's theory-to-MD gap split into the three approximations.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``chart`` (:func:`ladder_numbers`, with the dense theory curve),
        ``md_densities`` and ``attribution`` ((scene, [:func:`~needlebath.validation.ladder.attribute`
        of gamma_T, gamma_R]) per scene); ``ladder``: the judged scenes.
    """
    alpha = st.kind == "alpha"
    xkey = "restitution" if alpha else "mass_ratio"
    groups = {}
    for p in st.points:
        sc = dataclasses.replace(p.scene, density=1.0)
        key = (sc.restitution, sc.mass_ratio, sc.inertia)
        groups.setdefault(key, {"scene": sc.to_dict()})[rung(p)] = get(p)
    keys = sorted(groups, key=lambda k: k[0] if alpha else k[1])
    if alpha:
        xs = np.linspace(0.0, 1.0, 101)
        curve = theory_curve(xs, xs, np.ones_like(xs), np.full_like(xs, st.meta["inertia"]))
    else:
        xs = np.geomspace(min(k[1] for k in keys), max(k[1] for k in keys), 81)
        curve = theory_curve(xs, np.full_like(xs, 0.9), xs, np.full_like(xs, 1 / 12))
    rows = [(groups[k]["scene"], {m: groups[k].get(m) for m in RUNGS}) for k in keys]
    ladder = [{"scene": sc, "recs": recs, "cells": verdict_cells(sc, recs)} for sc, recs in rows]
    md_densities = sorted({p.scene.density for p in st.points if p.method == "md"})
    return Analysis(numbers={"chart": ladder_numbers(groups, keys, xkey, curve), "md_densities": md_densities,
                             "attribution": [(sc, [attribute([recs], q) for q, _ in QUANTITIES])
                                             for sc, recs in rows]},
                    ladder=ladder)


def render(st, a) -> Rendering:
    """The ladder figure of the study and its two tables, the verdict rows and the gap's split.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        One figure, ``<study name>.png``, and the two tables.
    """
    n = a.numbers
    alpha = st.kind == "alpha"
    xlabel, xlog = (("normal restitution alpha (dimensionless)", False) if alpha
                    else ("mass ratio m/M (dimensionless)", True))
    densities = ", ".join(f"{d:g}" for d in n["md_densities"]) or "-"
    caption = (f"{st.title}. Top: line, theory; markers, contact DSMC (circles), encounter DSMC (diamonds) and MD at "
               f"n L^2 = {densities} (triangles); filled gamma_T, open gamma_R. Lower panels: each rung "
               f"minus the rung before, in % with one combined error bar. Each difference measures one approximation: "
               f"DSMC − theory the Gaussian ansatz, encounter − contact DSMC the single-contact collision "
               f"(recollisions, chatter, sliding with the same point), MD − encounter the finite density.")
    fig = ladder_figure(f"{st.name}.png", st.title, caption, n["chart"], xlabel, xlog)
    tables = [Table(VERDICT_TITLES, [row["cells"] for row in a.ladder],
                    "Each rung against the rung before it (the verdict figure: Verdict above)", folded=True),
              Table(["scene", "γT: MD − theory and its split", "γR: MD − theory and its split"],
                    [[scene_label(sc)] + [attribution_text(att) for att in atts] for sc, atts in n["attribution"]],
                    "How much of each scene's theory-to-MD gap each approximation accounts for "
                    "(% of the gap, with error bars; the three add up to 100 %)")]
    return Rendering(tables=tables, figures=[fig])
