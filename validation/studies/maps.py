"""Stability maps: each method over (alpha, m/M) and (alpha, n L^2), every cell classified
against its reference (converges, biased, slow, or how it failed).

The references: the theory against the exact contact DSMC, the DSMC against the theory
(a yellow cell is the Gaussian ansatz's error), the MD against its own dilute limit, the
encounter DSMC (a yellow cell is the finite density's effect, not an error of the MD).
"""

from __future__ import annotations

import dataclasses
import math

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, encounter_point, md_point, theory_point
from needlebath.validation.ladder import K_AGREE, QUANTITIES, compare, is_ok
from needlebath.validation.report import Figure
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import paired

ORDER = 90
SUMMARY = {}
#: Relative error bar above which a map cell is "slow" (at the map's budget).
SLOW_TARGET = {"theory": math.inf, "dsmc": 0.01, "md": 0.05}
_REF_NAME = {"theory": "the exact contact DSMC", "dsmc": "the Gaussian theory",
             "md": "its dilute limit, the encounter DSMC"}


def studies(b) -> list[Study]:
    """The stability maps' points: for each method (theory, dsmc, md) and each axis (m/M, n L^2),
    every cell of (alpha, axis) as a pair (the method's point, its reference).

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        Six studies ``map_<method>_<axis>``, the points laid out in pairs, alpha-major. The
        MD's map over m/M runs at the budget's ``md_density``.
    """
    out = []
    for method in ("theory", "dsmc", "md"):
        for axis, values in (("mass_ratio", b.map_mass_ratios), ("density", b.map_densities)):
            pts = []
            for a in b.map_alphas:
                for v in values:
                    s = Scene(restitution=a, inertia=1 / 12, **{axis: v})
                    if method == "theory":
                        pts += [theory_point(s), dsmc_point(s, b, collisions=b.map_collisions)]  # and its reference
                    elif method == "dsmc":
                        pts += [dsmc_point(s, b, collisions=b.map_collisions), theory_point(s)]
                    else:
                        # the MD against its own dilute limit: green where it converges to it
                        if axis == "mass_ratio":
                            s = dataclasses.replace(s, density=b.md_density)
                        pts += [md_point(s, b, collisions=b.map_md_collisions, time_limit=b.map_time_limit),
                                encounter_point(s, b, collisions=b.enc_map_collisions)]
            out.append(Study(f"map_{method}_{axis}", f"Stability map of {method} over (alpha, "
                             f"{'m/M' if axis == 'mass_ratio' else 'n L^2'})", "map", tuple(pts),
                             {"method": method, "axis": axis, "alphas": b.map_alphas, "values": values,
                              "time_limit": b.map_time_limit if method == "md" else None}))
    return out


def classify(rec, ref, method, k=K_AGREE):
    """(category, note): the note gives the worst departure in % and in error bars.

    Parameters
    ----------
    rec : dict or None
        The method's record of the cell.
    ref : dict or None
        Its reference's record.
    method : str
        ``theory``, ``dsmc`` or ``md`` (the key of :data:`SLOW_TARGET`).
    k : float
        Threshold in combined error bars beyond which a cell is ``biased``.

    Returns
    -------
    tuple of (str, str)
        ``missing`` (no record), the failure's category (note ``killed`` past a time limit),
        ``biased`` (worst of γT, γR beyond k from the reference), ``slow`` (a relative error
        bar above :data:`SLOW_TARGET`) or ``converges``; and the note.
    """
    if rec is None:
        return "missing", ""
    if not is_ok(rec):
        cat = rec.get("failure") or "error"
        return cat, ("killed" if "time limit" in (rec.get("message") or "") else cat)
    note = ""
    if is_ok(ref):
        cmp = [compare(rec, ref, q) for q, _ in QUANTITIES]
        worst = max(cmp, key=lambda c: abs(c[2]))
        note = f"{100 * worst[3]:+.1f}%\n{abs(worst[2]):.1f}σ"
        if abs(worst[2]) > k:
            return "biased", note
    rel = max((rec.get(f"{q}_err") or 0.0) / abs(rec[q]) for q in ("gamma_T", "gamma_R") if rec[q])
    if rel > SLOW_TARGET[method]:
        return "slow", note
    return "converges", note


def analyse(st, get) -> Analysis:
    """Every cell of the map classified against its reference (:func:`classify`).

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``categories`` and ``notes``, grids of shape (alphas, values);
        ``record``: the categories.
    """
    method, alphas, values = st.meta["method"], st.meta["alphas"], st.meta["values"]
    cats = [["missing"] * len(values) for _ in alphas]
    notes = [[""] * len(values) for _ in alphas]
    for i, j, rec, ref in paired(st.points, get, len(values)):  # (point, its reference) pairs
        cats[i][j], notes[i][j] = classify(rec, ref, method)
    return Analysis(numbers={"categories": cats, "notes": notes}, record={"categories": cats})


def render(st, a) -> Rendering:
    """The stability map of the study's method over (alpha, axis).

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        One figure, ``<study name>.png``, with its caption.
    """
    method, axis = st.meta["method"], st.meta["axis"]
    xlabel = "mass ratio m/M" if axis == "mass_ratio" else "bath density n L^2"
    ax = charts.stability_map(a.numbers["categories"], st.meta["values"], st.meta["alphas"], xlabel=xlabel,
                              notes=a.numbers["notes"])
    ref_name = _REF_NAME[method]
    ax.set_title(f"{method}: stability over (alpha, {xlabel}); reference: {ref_name}", fontsize=9)
    slow = (f"; slow = relative error bar above {SLOW_TARGET[method]:.0%} at this budget"
            if math.isfinite(SLOW_TARGET[method]) else "; the theory is never slow")
    caption = (f"Stability map of {method}; each cell gives the worst departure from {ref_name} in % and in "
               f"combined error bars (biased beyond k = {K_AGREE:g}){slow}"
               + (f" or not finished within {st.meta['time_limit']:g} CPU s. " if st.meta.get("time_limit") else ". ")
               + {"dsmc": "For the DSMC a yellow cell is the Gaussian ansatz's error, the DSMC being exact for the "
                          "paper's equation.",
                  "md": "The MD is measured against its own dilute limit: green where it converges to it; a yellow "
                        "cell is the finite density's effect beyond the error bars (the MD − encounter rung), not an "
                        "error of the MD.",
                  }.get(method, "Look for the region where it stops being green."))
    return Rendering(figures=[Figure(f"{st.name}.png", charts.png_bytes(ax), caption)])
