"""Where the paper's equation holds in the dilute limit: contact against encounter DSMC over
a plane of scenes, (alpha, m/M) and (alpha, I/(M L^2)).

Their difference is the single-contact collision's error (recollisions, chatter, sliding
with the same point); a cell is within 1 % when both temperatures are, with an error bar of
at most 1 %.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, encounter_point
from needlebath.validation.ladder import ONE_PERCENT, QUANTITIES, compare, is_ok
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import cell_notes, diagnostic, num, paired

ORDER = 80
SUMMARY = {"validity": {}}
_AXIS_NAME = {"mass_ratio": "m/M", "inertia": "I/(M L^2)"}


def studies(b) -> list[Study]:
    """The validity planes' points: contact and encounter DSMC at each (alpha, m/M) and each
    (alpha, I/(M L^2)) of the budget's grids, four times the collisions where m/M < 0.05.

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        ``validity_mass_ratio`` and ``validity_inertia``, the points laid out in pairs
        (contact, encounter), alpha-major.
    """
    out = []
    for axis, values in (("mass_ratio", b.validity_mass_ratios), ("inertia", b.validity_inertias)):
        pts = []
        for a in b.validity_alphas:
            for v in values:
                sv = Scene(restitution=a, **{axis: v})
                # a heavy needle relaxes slowly (long correlation times): more collisions there
                c = b.validity_collisions * (4 if sv.mass_ratio < 0.05 else 1)
                pts += [dsmc_point(sv, b, collisions=c), encounter_point(sv, b, collisions=c)]
        out.append(Study(f"validity_{axis}", f"Where the paper's equation holds in the dilute limit: contact "
                         f"against encounter DSMC over (alpha, {'m/M' if axis == 'mass_ratio' else 'I/(M L^2)'})",
                         "validity", tuple(pts), {"axis": axis, "alphas": b.validity_alphas, "values": values}))
    return out


def headline(alphas, values, within, worst, name) -> str:
    """One sentence: the scenes where the paper's equation is within 1 % of its dilute limit.

    Parameters
    ----------
    alphas : sequence of float
        The plane's restitutions (rows).
    values : sequence of float
        The plane's values of the other axis (columns).
    within : numpy.ndarray of bool
        Shape (len(alphas), len(values)): both temperatures within 1 %, resolved.
    worst : numpy.ndarray of float
        Same shape: the worse of the two departures in % (NaN: not measured).
    name : str
        The other axis' name (``m/M`` or ``I/(M L^2)``).

    Returns
    -------
    str
        The sentence, with the largest departure measured.
    """
    parts = []
    for i, a in enumerate(alphas):
        ok = [v for j, v in enumerate(values) if within[i, j]]
        if ok:
            parts.append(f"alpha = {a:g}: {name} = {', '.join(f'{v:.3g}' for v in ok)}")
    finite = worst[np.isfinite(worst)]
    tail = f"; elsewhere it departs by up to {finite.max():.1f} %" if finite.size else ""
    if not parts:
        return f"Over (alpha, {name}) the paper's equation is nowhere within 1 % of its dilute limit{tail}."
    return f"Over (alpha, {name}) the paper's equation is within 1 % of its dilute limit (γT and γR) at " \
           + "; ".join(parts) + tail + "."


def analyse(st, get) -> Analysis:
    """Contact against encounter DSMC in each cell: the relative differences of γT and γR, and
    whether both are within 1 % with an error bar of at most 1 %.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``worst`` and ``within`` (grids of shape (alphas, values)), ``missing``
        and ``cells``; ``summary``: ``validity`` with the headline and the cells;
        ``headline``: :func:`headline`.
    """
    axis, alphas, values = st.meta["axis"], st.meta["alphas"], st.meta["values"]
    worst = np.full((len(alphas), len(values)), np.nan)
    within = np.zeros((len(alphas), len(values)), dtype=bool)
    missing = {}
    cells = []
    for i, j, c, e in paired(st.points, get, len(values)):
        if not (is_ok(c) and is_ok(e)):
            missing[(i, j)] = "missing" if c is None or e is None else "failed"
            continue
        cmp = {q: compare(c, e, q) for q, _ in QUANTITIES}
        w = max(cmp.values(), key=lambda x: abs(x[3]))
        worst[i, j] = 100 * abs(w[3])
        rel_err = max(x[1] / abs(e[q]) for q, x in cmp.items())
        resolved = rel_err <= ONE_PERCENT
        within[i, j] = resolved and all(abs(x[3]) <= ONE_PERCENT for x in cmp.values())
        cell = {"restitution": alphas[i], axis: values[j], "within_one_percent": bool(within[i, j]),
                "resolved": resolved, "recollision_fraction": diagnostic(e, "recollision_fraction")}
        for q, _ in QUANTITIES:
            cell[q] = {"contact": c[q], "encounter": e[q], "rel": cmp[q][3],
                       "rel_err": cmp[q][1] / abs(e[q]) if e[q] else math.nan, "sigma": cmp[q][2]}
        cell["_worst"] = "γT" if w is cmp["gamma_T"] else "γR"
        cell["_index"] = (i, j)
        cells.append(cell)
    line = headline(alphas, values, within, worst, _AXIS_NAME[axis])
    public = [{k: v for k, v in cell.items() if not k.startswith("_")} for cell in cells]
    return Analysis(numbers={"worst": worst, "within": within, "missing": missing, "cells": cells},
                    summary={"validity": {axis: {"headline": line, "cells": public}}}, headline=line)


def render(st, a) -> Rendering:
    """The validity map over the plane, its headline and the table of cells.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The headline, the table and one figure, ``<study name>.png``.
    """
    axis, alphas, values = st.meta["axis"], st.meta["alphas"], st.meta["values"]
    n = a.numbers
    notes = cell_notes(alphas, values, n["missing"])
    rows = []
    for cell in n["cells"]:
        i, j = cell["_index"]
        w = cell["gamma_T"] if cell["_worst"] == "γT" else cell["gamma_R"]
        notes[i][j] = (f"{cell['_worst']} {100 * w['rel']:+.2g}%\n{abs(w['sigma']):.1f}σ"
                       + ("" if cell["resolved"] else "\n(err > 1 %)"))
        rows.append([f"{alphas[i]:g}", f"{values[j]:.4g}"]
                    + [f"{100 * cell[q]['rel']:+.2f} ± {100 * cell[q]['rel_err']:.2f}% ({cell[q]['sigma']:+.1f}σ)"
                       for q, _ in QUANTITIES]
                    + [num(cell["recollision_fraction"]),
                       "yes" if cell["within_one_percent"] else ("no" if cell["resolved"]
                                                                 else "unresolved (error > 1 %)")])
    name = _AXIS_NAME[axis]
    ax = charts.value_map(n["worst"], values, alphas,
                          xlabel=f"{'mass ratio m/M' if axis == 'mass_ratio' else 'inertia I/(M L^2)'}",
                          cbar_label="|contact − encounter| / encounter, worst of γT, γR (%)", notes=notes,
                          mark=n["within"], mark_label="within 1 % (γT and γR)", vmin=0.05)
    ax.set_title(f"Where the paper's equation holds in the dilute limit, over (alpha, {name})", fontsize=9)
    fig = Figure(f"{st.name}.png", charts.png_bytes(ax),
                 f"Contact DSMC (the paper's equation) against encounter DSMC (its exact dilute limit) over (alpha, "
                 f"{name}); each cell: the worse of γT and γR in % and in combined error bars; outlined: both within "
                 f"1 % with an error bar of at most 1 %. The difference is the single-contact collision's error "
                 f"(recollisions, chatter, sliding with the same point); the encounter solver's recollision fraction "
                 f"is in the table.")
    table = Table(["alpha", name, "contact − encounter γT", "contact − encounter γR", "recollision fraction (encounter)",
                   "within 1 %"], rows, "Contact DSMC against encounter DSMC, relative to the encounter value")
    return Rendering(text=[a.headline], tables=[table], figures=[fig])
