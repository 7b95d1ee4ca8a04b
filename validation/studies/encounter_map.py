"""The encounter solver over (alpha, m/M): its cost per encounter, contacts, capped
encounters, and where the collapse regularisation v_c matters (the same scene at v_c and at
v_c / 4, independent runs)."""

from __future__ import annotations

import math

import numpy as np

from needlebath.explicit_md import DEFAULT_COLLAPSE_SPEED
from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import encounter_point
from needlebath.validation.ladder import K_AGREE, QUANTITIES, compare, is_ok
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import cell_notes, diagnostic, num, paired

ORDER = 100
SUMMARY = {}
#: The collapse speed of the hops the map compares with the default (the exact slide), in
#: sqrt(T/M): a quarter of the MD's v_c at M = m.
SMALL_COLLAPSE_SPEED = DEFAULT_COLLAPSE_SPEED / 4
#: The encounter solver's diagnostics in the table, in its order.
DIAGNOSTICS = ("recollision_fraction", "hops_per_collision", "miss_fraction", "encounter_time")


def studies(b) -> list[Study]:
    """The encounter map's points: the encounter DSMC at each (alpha, m/M) of the map's grid, with
    the exact slide (the default) and with hops at :data:`SMALL_COLLAPSE_SPEED`.

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``map_encounter_mass_ratio``, the points laid out in pairs, alpha-major.
    """
    pts = []
    for a in b.map_alphas:  # (default: the exact slide, hops at SMALL_COLLAPSE_SPEED) pairs, alpha-major
        for m in b.map_mass_ratios:
            s = Scene(restitution=a, mass_ratio=m)
            pts += [encounter_point(s, b, collisions=b.enc_map_collisions),
                    encounter_point(s, b, collisions=b.enc_map_collisions, collapse_speed=SMALL_COLLAPSE_SPEED)]
    return [Study("map_encounter_mass_ratio", "The encounter solver over (alpha, m/M): cost per encounter, "
                  "contacts, capped encounters, and where v_c matters", "encounter_map", tuple(pts),
                  {"alphas": b.map_alphas, "values": b.map_mass_ratios, "small_vc": SMALL_COLLAPSE_SPEED})]


def analyse(st, get) -> Analysis:
    """Each cell's CPU microseconds per encounter, the solver's diagnostics, capped encounters
    (both runs), and hops − slide.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``cost`` and ``matters`` (hops − slide beyond k combined error bars),
        grids of shape (alphas, values); ``failures``, ``cells`` and the default run's
        ``collapse_speed``.
    """
    alphas, values = st.meta["alphas"], st.meta["values"]
    cost = np.full((len(alphas), len(values)), np.nan)
    matters = np.zeros((len(alphas), len(values)), dtype=bool)
    failures, cells = {}, []
    for i, j, r, rs in paired(st.points, get, len(values)):
        if not is_ok(r):
            failures[(i, j)] = "missing" if r is None else f"failed ({r.get('failure')})"
            continue
        n = r.get("encounters") or 0  # CPU per encounter: the cost of one two-body encounter
        us = 1e6 * (r.get("cpu_seconds") or 0.0) / n if n else math.nan
        cost[i, j] = us
        cell = {"index": (i, j), "cpu_us": us,
                "capped": (diagnostic(r, "capped_encounters") or 0)
                + ((diagnostic(rs, "capped_encounters") or 0) if is_ok(rs) else 0),
                "contacts_per_encounter": diagnostic(r, "contacts_per_encounter"),
                **{k: diagnostic(r, k) for k in DIAGNOSTICS}, "small_vc": None}
        if is_ok(rs):
            cmp = [compare(rs, r, q) for q, _ in QUANTITIES]
            worst = max(cmp, key=lambda c: abs(c[2]))
            matters[i, j] = abs(worst[2]) > K_AGREE
            cell["small_vc"] = {"worst": worst, "compare": cmp}
        cells.append(cell)
    pts = list(st.points)
    vc0 = diagnostic(get(pts[0]), "collapse_speed") if pts else None
    return Analysis(numbers={"cost": cost, "matters": matters, "failures": failures, "cells": cells,
                             "collapse_speed": vc0})


def render(st, a) -> Rendering:
    """The map of the cost per encounter, outlined where v_c matters, and the diagnostics' table.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The table and one figure, ``<study name>.png``.
    """
    alphas, values, small = st.meta["alphas"], st.meta["values"], st.meta["small_vc"]
    n = a.numbers
    notes = cell_notes(alphas, values, n["failures"])
    rows = []
    for c in n["cells"]:
        i, j = c["index"]
        vc_text, vc_cell = f"hops {small:g}: -", "-"
        if c["small_vc"] is not None:
            w = c["small_vc"]["worst"]
            vc_text = f"hops {small:g}: {100 * w[3]:+.2g}% ({abs(w[2]):.1f}σ)"
            vc_cell = ", ".join(f"{name} {100 * x[3]:+.2f}% ({x[2]:+.1f}σ)"
                                for x, (_, name) in zip(c["small_vc"]["compare"], QUANTITIES))
        notes[i][j] = f"{c['cpu_us']:.3g} µs, {num(c['contacts_per_encounter'])} contacts\ncapped {c['capped']:g}\n{vc_text}"
        rows.append([f"{alphas[i]:g}", f"{values[j]:g}", f"{c['cpu_us']:.3g}", num(c["contacts_per_encounter"]),
                     num(c["recollision_fraction"]), num(c["hops_per_collision"]), num(c["miss_fraction"]),
                     num(c["encounter_time"]), f"{c['capped']:g}", vc_cell])
    ax = charts.value_map(n["cost"], values, alphas, xlabel="mass ratio m/M",
                          cbar_label="CPU microseconds per encounter (burn-in included)", notes=notes, mark=n["matters"],
                          mark_label=f"hops at v_c = {small:g} move γT or γR beyond k = {K_AGREE:g} error bars from the slide")
    ax.set_title("The encounter solver over (alpha, m/M): cost, contacts, capped encounters, v_c", fontsize=9)
    fig = Figure(f"{st.name}.png", charts.png_bytes(ax),
                 f"Encounter DSMC: CPU time per encounter with contact (colour), mean contacts per encounter, "
                 f"encounters that hit the contact budget (both runs), and the change from the exact sliding phase "
                 f"(the default) to hops at v_c = {small:g} sqrt(T/M) (independent runs, % and combined "
                 f"error bars); outlined where that change exceeds k = {K_AGREE:g} error bars.")
    table = Table(["alpha", "m/M", "CPU µs per encounter", "contacts per encounter", "recollision fraction",
                   "hops per collision", "miss fraction", "encounter time", "capped encounters",
                   f"hops at v_c = {small:g} − slide"], rows, "Encounter solver diagnostics")
    return Rendering(tables=[table], figures=[fig])
