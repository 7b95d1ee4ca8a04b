"""Thermalisation in time: every rung's relaxation from a hot, non-rotating start, on n t.

The Boltzmann equation's clock runs at n: times are given as n t, and each method's scene
converts them with its own density (the MD runs near the dilute limit). The theory's ODEs
assume the needle's velocity distribution is isotropic (theta averaged out, as in eq 9),
which holds when the needle turns many times between collisions, i.e. at low density; at
n L^2 = 1 the axial velocity relaxes only through rotation and lags, so the contact DSMC
runs at both densities.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.ladder import K_AGREE, RUNG_LABEL
from needlebath.validation.points import Point, rung
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study

ORDER = 40
SUMMARY = {}
#: Pairs of ensembles compared at the same density besides "against the theory": (upper, lower).
RUNG_PAIRS = (("MD", "encounter DSMC"), ("encounter DSMC", "contact DSMC"))


def studies(b) -> list[Study]:
    """The relaxation's points from gamma_T = 3, gamma_R = 0.2 (alpha = 0.5, M = m, I = 1/12):
    the theory and the contact DSMC at n L^2 = 1, and the contact DSMC, the MD and the
    encounter DSMC at the budget's ``md_density``, all on the same grid of n t in [0, 6].

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``relax``; each point's times are n t divided by its density (t in
        L sqrt(M/T)).
    """
    s = Scene(restitution=0.5, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    scaled = np.linspace(0.0, 6.0, b.relax_times)
    start = dict(gamma_T0=3.0, gamma_R0=0.2)
    md_scene = dataclasses.replace(s, density=b.md_density)
    pts = [Point.make("theory", s, task="relax", times=tuple(scaled), **start),
           Point.make("dsmc", md_scene, task="relax", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start),
           Point.make("dsmc", s, task="relax", replicas=b.relax_replicas, times=tuple(scaled), **start),
           Point.make("md", md_scene, task="relax", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start),
           # the MD's dilute limit, on the MD's clock (the encounter operator's time unit is 1/n)
           Point.make("dsmc", md_scene, task="relax", operator="encounter", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start)]
    return [Study("relax", "Thermalisation in time from gamma_T = 3, gamma_R = 0.2 (alpha = 0.5, M = m)",
                  "relax", tuple(pts), start)]


def analyse(st, get) -> Analysis:
    """Each ensemble's curves on n t, and their worst deviation from the theory and from the rung
    below at the same density.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``curves`` (label -> times in n t, gamma_T, gamma_R and errors, none
        for the theory), ``failures`` ((rung label, message) of failed points) and
        ``comparisons`` (per pair and quantity: worst deviation in combined error bars, the
        fraction of times within k, the worst abs(difference)).
    """
    curves, failures = {}, []
    for p in st.points:
        r = get(p)
        if r is None or r.get("status") != "ok":
            if r is not None:
                failures.append((RUNG_LABEL[rung(p)], r.get("message")))
            continue
        label = "theory" if p.method == "theory" else f"{RUNG_LABEL[rung(p)]} (n L^2 = {p.scene.density:g})"
        curves[label] = {k: r.get(k) for k in ("times", "gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err")}
        curves[label]["times"] = [t * p.scene.density for t in r["times"]]  # n t, the Boltzmann equation's clock
        if label == "theory":
            curves[label]["gamma_T_err"] = curves[label]["gamma_R_err"] = None
    pairs = [(label, "theory") for label in curves if label != "theory"]
    for hi, lo in RUNG_PAIRS:
        for a in curves:
            for b in curves:
                if a.startswith(hi + " (") and b.startswith(lo + " (") and a.split(" (")[1] == b.split(" (")[1]:
                    pairs.append((a, b))
    comparisons = []
    for a, b in pairs:
        if a not in curves or b not in curves or curves[a].get("gamma_T_err") is None:
            continue
        ca, cb = curves[a], curves[b]
        if len(ca["gamma_T"]) != len(cb["gamma_T"]):
            continue
        for q in ("gamma_T", "gamma_R"):
            ea = np.asarray(ca[f"{q}_err"], float)
            eb = np.zeros_like(ea) if cb.get(f"{q}_err") is None else np.asarray(cb[f"{q}_err"], float)
            err = np.hypot(ea, eb)
            diff = np.asarray(ca[q], float) - np.asarray(cb[q], float)
            finite = np.isfinite(diff) & (err > 0)
            dev = diff[finite] / err[finite]
            comparisons.append({"ensemble": a, "against": b, "quantity": q,
                                "worst_sigma": float(np.max(np.abs(dev))) if finite.any() else math.nan,
                                "fraction_within_k": float(np.mean(np.abs(dev) <= K_AGREE)) if finite.any() else math.nan,
                                "worst_difference": float(np.nanmax(np.abs(diff)))})
    return Analysis(numbers={"curves": curves, "failures": failures, "comparisons": comparisons})


def render(st, a) -> Rendering:
    """The relaxation chart and the table of comparisons.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The failures as text; when any curve has a result, the figure ``relaxation.png``
        and the table.
    """
    n = a.numbers
    text = [f"{label} relaxation failed: {message}" for label, message in n["failures"]]
    if not n["curves"]:
        return Rendering(text=text)
    ax = charts.relaxation(n["curves"])
    ax.set_title(st.title, fontsize=10)
    fig = Figure("relaxation.png", charts.png_bytes(ax),
                 "Relaxation of gamma_T (solid/filled) and gamma_R (dashed/open) from a hot, non-rotating start, "
                 "against n t; look at whether each ensemble follows the rung below it at all times, not only at the "
                 "end. The theory's ODEs assume an isotropic needle velocity (orientation averaged out, eq 9), true "
                 "when the needle turns many times between collisions (low n L^2); the contact DSMC at n L^2 = 1 "
                 "shows what that assumption costs. The encounter DSMC is the MD's dilute limit on the MD's clock.")
    rows = [[c["ensemble"], c["against"], c["quantity"], f"{c['worst_sigma']:.1f}",
             f"{100 * c['fraction_within_k']:.0f}%", f"{c['worst_difference']:.4f}"] for c in n["comparisons"]]
    table = Table(["ensemble", "against", "quantity", "worst |dev| (combined error bars)", f"times within k={K_AGREE:g}",
                   "worst |difference|"], rows,
                  "Relaxation curves against the theory and against the rung below them, on the same n t grid")
    return Rendering(text=text, tables=[table], figures=[fig])
