"""Breakdown of the dilute limit: the MD against the encounter limit as n L^2 grows.

For each needle (alpha, m/M) the MD runs at several densities; the rungs below it do not
depend on the density. The leading density correction is a weighted line through the MD
at n L^2 <= ``fit_max_density`` and the encounter limit as the point n = 0
(:func:`validation.ladder.density_slope`), which says where the MD departs by 1 %.

The density gap MD − encounter is split at the fed encounter rung
(:mod:`needlebath.dsmc.arrivals`): a second phase (:func:`followups`, run by the suite after
the MD points, resumable like every point) runs the encounter operator fed the arrivals each
MD point measured; bath = fed − encounter, remainder = MD − fed. Beside every MD point runs
the overlap-only MD (``returns=False``: points are forgotten when they leave the needle's
disk, fresh entries are not checked against the needle's past), which splits the remainder
into overlap = overlap-only − encounter and correlation = MD − overlap-only − bath
(:func:`validation.ladder.split_density`). An MD record without the arrival fields gets no
fed point and no split (the report's notes say which).
"""

from __future__ import annotations

import dataclasses
import math

from needlebath.dsmc.arrivals import MD_FIELDS, Arrivals, from_record, input_error
from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, encounter_point, fed_point, md_point, theory_point
from needlebath.validation.ladder import (DENSITY_PARTS, K_AGREE, ONE_PERCENT, QUANTITIES, VERDICT_TITLES, compare,
                                          density_slope, is_ok, scene_label, split_carrier, split_density,
                                          verdict_cells)
from needlebath.validation.points import rung
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import diagnostic, num, pm
from needlebath.validation.studies.steady import HISTOGRAM_ALPHAS

ORDER = 30
SUMMARY = {"density_slopes": [], "density_split": []}
#: The encounter solver's diagnostics in the table, in its order.
ENCOUNTER_DIAGNOSTICS = ("recollision_fraction", "hops_per_collision", "contacts_per_encounter", "miss_fraction",
                         "encounter_time", "overlap_density", "capped_encounters")


def studies(b) -> list[Study]:
    """The breakdown's points: for each needle (alpha of ``breakdown_alphas``, m/M of
    ``breakdown_needles``, I = 1/12) the theory, the contact and the encounter DSMC, and the MD and
    the overlap-only MD at each density (``breakdown_densities``, or ``densities``, for M = m;
    ``needle_densities`` otherwise).

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``density``; its ``meta`` holds the needles and their densities, the
        fit's largest density and the fed points' collisions and replicas.
    """
    pts, configs = [], []
    for a in b.breakdown_alphas:
        for m in b.breakdown_needles:
            s = Scene(restitution=a, mass_ratio=m, inertia=1 / 12, density=1.0)
            ns = tuple(b.breakdown_densities or b.densities) if m == 1.0 else tuple(b.needle_densities)
            configs.append((a, m, ns))
            hist = (a in HISTOGRAM_ALPHAS and m == 1.0) or None  # the same point as Fig. 2's
            pts += [theory_point(s), dsmc_point(s, b, histograms=hist), encounter_point(s, b)]
            pts += [md_point(dataclasses.replace(s, density=n), b) for n in ns]
            pts += [md_point(dataclasses.replace(s, density=n), b, returns=False) for n in ns]
    return [Study("density", "Breakdown of the dilute limit: MD against the encounter limit as n L^2 grows",
                  "density", tuple(pts), {"alphas": b.breakdown_alphas, "configs": tuple(configs),
                                          "fit_max_density": b.fit_max_density, "fed_collisions": b.enc_collisions,
                                          "fed_replicas": b.fed_replicas})]


def followups(st, get) -> list:
    """The study's second phase: one fed encounter point per MD point whose record holds the
    measured arrivals (:func:`needlebath.dsmc.arrivals.from_record`), at the encounter
    limit's collisions and replicas.

    Parameters
    ----------
    st : Study
        The density study.
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    list of Point
        The fed encounter points (:func:`needlebath.validation.budget.fed_point`).
    """
    out = []
    for p in st.points:
        if rung(p) == "md":
            arrivals = from_record(get(p)) if is_ok(get(p)) else None
            if arrivals is not None:
                out.append(fed_point(p, arrivals, st.meta["fed_collisions"], st.meta["fed_replicas"]))
    return out


def _first(st, get, r, **scene):
    for p in st.points:
        if rung(p) == r and all(getattr(p.scene, k) == v for k, v in scene.items()):
            return get(p)
    return None


def _slope_entry(a, m, q, e, good, n_max):
    """The density slope of one needle and quantity, n L^2 at 1 %, the first density beyond 1 %."""
    fit = None
    if is_ok(e):
        fit = density_slope([n for n, _ in good], [r[q] for _, r in good],
                            [r.get(f"{q}_err") or 0.0 for _, r in good], e[q], e.get(f"{q}_err") or 0.0, n_max)
    entry = {"restitution": a, "mass_ratio": m, "inertia": 1 / 12, "quantity": q, "fit": fit,
             "limit": e[q] if is_ok(e) else None, "limit_err": (e.get(f"{q}_err") or 0.0) if is_ok(e) else None,
             "overlap_density": diagnostic(e, "overlap_density") if is_ok(e) else None, "n_one_percent": None,
             "n_one_percent_err": None, "first_density_beyond_one_percent": None}
    if fit is not None and e[q]:
        entry["relative_slope"] = fit["slope"] / e[q]
        entry["relative_slope_err"] = fit["slope_err"] / abs(e[q])
        if abs(fit["slope"]) > K_AGREE * fit["slope_err"]:
            n1 = ONE_PERCENT * abs(e[q]) / abs(fit["slope"])
            entry["n_one_percent"], entry["n_one_percent_err"] = n1, n1 * fit["slope_err"] / abs(fit["slope"])
    if is_ok(e):
        for n, r in good:
            diff, err, dev, rel = compare(r, e, q)
            if abs(rel) > ONE_PERCENT and abs(diff) - ONE_PERCENT * abs(e[q]) > K_AGREE * err:
                entry["first_density_beyond_one_percent"] = n
                break
    return entry


def analyse(st, get) -> Analysis:
    """Per needle and quantity, the MD against n L^2 with its dilute limit and the fitted leading
    density correction; per MD density, the verdict row and the split of MD − encounter at the
    fed rung and the overlap-only MD.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``panels`` (per needle, one per quantity), ``diagnostic_curves``,
        ``diagnostics``, ``slopes``, ``n_max``, ``splits`` and ``unsplit`` (the MD points
        without measured arrivals); ``ladder``: one judged row per MD density; ``summary``:
        ``density_slopes`` and ``density_split``; ``notes`` for the unsplit points.
    """
    configs, n_max = st.meta["configs"], st.meta["fit_max_density"]
    ladder, slopes, panels, diag_curves, diag_rows = [], [], [], [], []
    splits, unsplit = [], []
    for a, m, ns in configs:
        t = _first(st, get, "theory", restitution=a, mass_ratio=m)
        d = _first(st, get, "dsmc", restitution=a, mass_ratio=m)
        e = _first(st, get, "encounter", restitution=a, mass_ratio=m)
        mds = sorted([(p.scene.density, get(p)) for p in st.points
                      if rung(p) == "md" and p.scene.restitution == a and p.scene.mass_ratio == m],
                     key=lambda x: x[0])
        label = f"alpha={a:g}, m/M={m:g}"
        for n, r in mds:
            scene = dict(Scene(restitution=a, mass_ratio=m, inertia=1 / 12, density=n).to_dict())
            recs = {"theory": t, "dsmc": d, "encounter": e, "md": r}
            judged = {"scene": scene, "recs": recs, "cells": verdict_cells(scene, recs, density=True)}
            entry = _split_entry(scene, r, e, _first(st, get, "fed", restitution=a, mass_ratio=m, density=n),
                                 _first(st, get, "overlap", restitution=a, mass_ratio=m, density=n))
            if entry is not None:
                splits.append(entry)
                judged["split"] = {part: entry[part] for part in DENSITY_PARTS}
            elif is_ok(r) and from_record(r) is None:
                unsplit.append(scene_label(scene, density=True))
            ladder.append(judged)
        good = [(n, r) for n, r in mds if is_ok(r)]
        overlap = diagnostic(e, "overlap_density") if is_ok(e) else None
        row = []
        for q, _ in QUANTITIES:
            entry = _slope_entry(a, m, q, e, good, n_max)
            slopes.append(entry)
            row.append({"title": f"{label}, I = 1/12: {q}", "quantity": q,
                        "md": {"density": [n for n, _ in good], "value": [r[q] for _, r in good],
                               "err": [r.get(f"{q}_err") or 0.0 for _, r in good]},
                        "encounter": (e[q], e.get(f"{q}_err") or 0.0) if is_ok(e) else None,
                        "contact": (d[q], d.get(f"{q}_err") or 0.0) if is_ok(d) else None,
                        "theory": t[q] if is_ok(t) else None, "overlap_density": overlap, "fit": entry["fit"]})
        panels.append(row)
        diag_curves.append({"label": label, "density": [n for n, _ in good],
                            "recollision_fraction": [diagnostic(r, "recollision_fraction") for _, r in good],
                            "contact_time_fraction": [diagnostic(r, "contact_time_fraction") for _, r in good],
                            "limit_recollision_fraction": diagnostic(e, "recollision_fraction") if is_ok(e) else None})
        if is_ok(e):
            diag_rows.append({"needle": label, "density": None,
                              **{k: diagnostic(e, k) for k in ENCOUNTER_DIAGNOSTICS}})
        for n, r in good:
            diag_rows.append({"needle": label, "density": n, "contact_time_fraction": diagnostic(r, "contact_time_fraction"),
                              **{k: diagnostic(r, k) for k in ("recollision_fraction", "hops_per_collision")}})
    notes = ([f"density split: {len(unsplit)} MD point(s) have no measured arrivals (arrival_flux, "
              f"arrival_temperature_fresh, arrival_temperature_returning, returning_fraction), so no fed encounter "
              f"point and no split: {'; '.join(unsplit)}"] if unsplit else [])
    return Analysis(numbers={"panels": panels, "diagnostic_curves": diag_curves, "diagnostics": diag_rows,
                             "slopes": slopes, "n_max": n_max, "splits": splits, "unsplit": unsplit},
                    ladder=ladder, summary={"density_slopes": slopes, "density_split": splits}, notes=notes)


def _split_entry(scene, md, enc, fed, overlap=None) -> dict | None:
    """The density split of one MD point (:func:`validation.ladder.split_density`) with the
    arrivals it was fed (its targets, ``arrivals``) and the fed rung's own measures of them
    (``fed_arrivals``, the same keys with ``_err``), their inherited error on the fed gammas,
    the overlap-only MD's values, and which part carries the gap; None without a fed
    result."""
    if not (is_ok(fed) and fed.get("arrivals")):
        return None
    arrivals = Arrivals.from_dict(fed["arrivals"])
    in_err = {q: input_error(md, arrivals, fed[q]) for q, _ in QUANTITIES}
    split = split_density(md, enc, fed, in_err, overlap)
    if split is None:
        return None
    fed_arrivals = {}
    for name, key in MD_FIELDS.items():
        fed_arrivals[name] = fed.get(key)
        fed_arrivals[f"{name}_err"] = fed.get(f"{key}_err")
    return {"scene": scene, **split, "arrivals": arrivals.to_dict(), "fed_arrivals": fed_arrivals,
            "fed_input_err": in_err,
            "encounter": _values(enc), "md": _values(md), "overlap_md": _values(overlap) if is_ok(overlap) else None,
            "fed": {q: {"value": fed[q], "err": fed.get(f"{q}_err") or 0.0} for q, _ in QUANTITIES},
            "carrier": {q: split_carrier(split, q) for q, _ in QUANTITIES}}


def slope_text(slopes) -> list:
    """One sentence per fitted slope: the correction per unit n L^2 and where it reaches 1 %.

    Parameters
    ----------
    slopes : list of dict
        The analysis' slope entries: needle, quantity, ``fit``
        (:func:`~needlebath.validation.ladder.density_slope`), the relative slope and the
        density ``n_one_percent`` where the MD departs by 1 % (None when the slope is not
        resolved).

    Returns
    -------
    list of str
        The sentences; entries without a fit are left out.
    """
    out = []
    for s in slopes:
        f = s["fit"]
        if f is None:
            continue
        lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}"
        n1 = (f"the MD departs from the limit by 1 % at n L² ≈ {s['n_one_percent']:.2g} ± {s['n_one_percent_err']:.1g}"
              if s["n_one_percent"] is not None else "the slope is not resolved from zero")
        out.append(f"{lab}, {s['quantity']}: MD − encounter ≈ ({f['slope']:+.4f} ± {f['slope_err']:.4f}) n L² "
                   f"({100 * s['relative_slope']:+.2f} ± {100 * s['relative_slope_err']:.2f} % per unit n L², fit over "
                   f"n L² = {', '.join(f'{n:g}' for n in f['densities'])} and the limit, χ²/dof = "
                   f"{f['chi2']:.1f}/{f['dof']}); {n1}.")
    return out


def _slope_rows(slopes) -> list:
    rows = []
    for s in slopes:
        f = s["fit"]
        lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}"
        if f is None:
            rows.append([lab, s["quantity"], pm(s["limit"], s["limit_err"])] + ["-"] * 7 + [num(s["overlap_density"])])
            continue
        n1 = (f"{s['n_one_percent']:.3g} ± {s['n_one_percent_err']:.2g}" if s["n_one_percent"] is not None
              else f"not resolved (|slope| ≤ {K_AGREE:g}σ)")
        first = s["first_density_beyond_one_percent"]
        rows.append([lab, s["quantity"], pm(s["limit"], s["limit_err"]), ", ".join(f"{n:g}" for n in f["densities"]),
                     f"{f['slope']:+.4f} ± {f['slope_err']:.4f}",
                     f"{100 * s['relative_slope']:+.2f} ± {100 * s['relative_slope_err']:.2f}",
                     f"{f['intercept_minus_limit']:+.1f}σ", f"{f['chi2']:.1f}/{f['dof']}", n1,
                     "none measured" if first is None else f"{first:g}", num(s["overlap_density"])])
    return rows


def _diagnostic_rows(diags) -> list:
    rows = []
    for r in diags:
        if r["density"] is None:
            rows.append([r["needle"], "→ 0 (encounter DSMC)", num(r["recollision_fraction"]),
                         num(r["hops_per_collision"]), "-", num(r["contacts_per_encounter"]), num(r["miss_fraction"]),
                         num(r["encounter_time"]), num(r["overlap_density"]), num(r["capped_encounters"])])
        else:
            rows.append([r["needle"], f"{r['density']:g} (MD)", num(r["recollision_fraction"]),
                         num(r["hops_per_collision"]), num(r["contact_time_fraction"]), "-", "-", "-", "-", "-"])
    return rows


def render(st, a) -> Rendering:
    """The density breakdown figure, the recollision diagnostics, and the tables of slopes,
    verdicts, diagnostics and (when any scene was split) the density split.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The slope and split sentences, the tables, and the figures
        ``density_breakdown.png`` and ``density_diagnostics.png``.
    """
    n = a.numbers
    panels = n["panels"]
    fig, axes = charts.new_figure(len(panels), 2, size=(12.5, 3.6 * len(panels)))
    for i, row in enumerate(panels):
        for j, p in enumerate(row):
            charts.density_breakdown(p["md"], quantity=p["quantity"], encounter=p["encounter"], contact=p["contact"],
                                     theory=p["theory"], overlap_density=p["overlap_density"], fit=p["fit"],
                                     ax=axes[i, j], title=p["title"], legend=False)
    handles = {}
    for ax in axes.flat:  # one legend for the figure: every item any panel drew
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=4, fontsize=8)
    figs = [Figure("density_breakdown.png", charts.png_bytes(fig),
                   "MD (triangles) against its dilute limit, the encounter DSMC (green band, one error bar; dotted: "
                   "±1 %), and the paper's equation, the contact DSMC (hatched blue band), with the theory dashed. "
                   "Dash-dotted: the fitted leading density correction; dotted purple: the encounter solver's overlap "
                   "density. The MD's departure from the green band is the density effect; the gap between the green "
                   "and blue bands is the recollision effect, present at every density.")]
    ax = charts.contact_diagnostics(n["diagnostic_curves"])
    ax.set_title("Recollisions: MD against n L^2 (solid) and the encounter limit (dashed)", fontsize=9)
    figs.append(Figure("density_diagnostics.png", charts.png_bytes(ax),
                       "MD recollision fraction (solid) and time in sustained contact (dotted) against n L^2; dashed: "
                       "the encounter DSMC's recollision fraction (same definition), which the MD should reach as "
                       "n L^2 -> 0."))
    slope_table = Table(["needle (I = 1/12)", "quantity", "dilute limit (encounter DSMC)", "MD densities in the fit",
                         "slope d(MD)/d(n L²)", "relative slope (% per unit n L²)", "intercept − limit", "χ²/dof",
                         "n L² where MD departs 1 % (from the slope)",
                         f"first measured n L² beyond 1 % (by > {K_AGREE:g}σ)", "overlap density (encounter)"],
                        _slope_rows(n["slopes"]),
                        f"The leading density correction: weighted least squares of a line y0 + c n through the MD at "
                        f"n L² ≤ {n['n_max']:g} and the encounter limit as the point n = 0 (its error counted once); "
                        f"'intercept − limit' tests that the MD extrapolates to the encounter limit. The linear law "
                        f"and its range are those the data support: benchmarks/density_law.py (MD at n L² = 0.01 to "
                        f"0.3, up to 7.2e8 collisions per point) resolves neither an n ln n nor an n² term over that range "
                        f"(|z| ≤ 2.1 in all 8 needle-quantity pairs)")
    verdicts = Table(VERDICT_TITLES, [row["cells"] for row in a.ladder],
                     "The MD at each density against the rungs below it (which do not depend on the density; the "
                     "verdict figure: Verdict above)", folded=True)
    diagnostics = Table(["needle", "n L²", "recollision fraction", "hops per collision", "contact time fraction",
                         "contacts per encounter", "miss fraction", "encounter time", "overlap density",
                         "capped encounters"], _diagnostic_rows(n["diagnostics"]),
                        "Contact diagnostics: the MD at each density and the encounter DSMC (n L² → 0)")
    tables = [slope_table, verdicts, diagnostics]
    if n["splits"]:
        tables.append(Table(["scene", "quantity", "MD − encounter", "bath (fed − encounter)",
                             "overlap (overlap-only MD − encounter)", "correlation (MD − overlap-only − bath)",
                             "remainder (MD − fed)", "carried by", "arrivals fed (flux, T_f/T, T_r/T, f)",
                             "fed rung's own arrivals"], _split_rows(n["splits"]),
                            "The density gap split at the fed encounter rung and the overlap-only MD, in differences "
                            "of gamma (one standard error; the parts share records, so their errors are correlated). "
                            "The fed rung's own arrivals are measured with the MD's estimators and must equal the "
                            "arrivals fed within their error bars"))
        tables.append(Table(["scene", "quantity", "encounter (returns off, overlaps off)",
                             "fed (mean returns, overlaps off)", "overlap-only MD (returns off, overlaps on)",
                             "MD (returns on, overlaps on)"], _square_rows(n["splits"]),
                            "The four rungs of the density split, returns off/on by overlaps off/on: gamma with one "
                            "standard error (the fed rung's with the error it inherits from the MD's arrivals)"))
    return Rendering(text=slope_text(n["slopes"]) + split_text(n["splits"], n["unsplit"]), tables=tables,
                     figures=figs)


def split_text(splits, unsplit) -> list:
    """What the fed rung is, and for each scene which part carries the density gap.

    Parameters
    ----------
    splits : list of dict
        The analysis' split entries (:func:`~needlebath.validation.ladder.split_density` with
        the scene and the part carrying each quantity's gap).
    unsplit : list of str
        Labels of the MD points without measured arrivals.

    Returns
    -------
    list of str
        The paragraphs; empty when there is neither a split nor an unsplit point.
    """
    if not splits and not unsplit:
        return []
    out = ["The density gap MD − encounter splits at the fed encounter rung (the encounter operator fed the arrivals "
           "the MD measured at the same scene and density: fresh and returning points entering as two equilibrium "
           "fluxes at their measured temperatures, every encounter still alone): bath = fed − encounter is what the "
           "changed bath does, remainder = MD − fed what overlapping encounters and the correlations between the "
           "needle and returning points do. The overlap-only MD (every point forgotten when it leaves the needle's "
           "disk, so every arrival is a fresh equilibrium one, but several points may be inside at once) splits the "
           "remainder: overlap = overlap-only MD − encounter, correlation = MD − overlap-only MD − bath, what neither "
           "the overlaps nor the mean arrivals carry. The fed rung's arrivals are solved so that its own measures, by "
           "the MD's estimators, equal the MD's; its value's error includes what it inherits from the MD's errors of "
           "its inputs, with their correlations (dsmc.arrivals.input_error)."]
    held = fed_arrivals_held(splits)
    if held["compared"]:
        worst = max(held["deviations"], key=lambda d: abs(d[1]))
        out.append(f"The fed rung reproduces what it is fed: {held['within']} of {held['compared']} of its own arrival "
                   f"measures (flux, T_f, T_r, f, measured by the MD's estimators) are within k = {K_AGREE:g} of their "
                   f"error bars of the arrivals fed; the largest deviation is {worst[1]:+.1f}σ ({worst[0]}).")
    for sp in splits:
        carried = ", ".join(f"{name} {sp['carrier'][q]}" for q, name in QUANTITIES)
        out.append(f"{scene_label(sp['scene'], density=True)}: the part carrying MD − encounter (the larger one "
                   f"resolved at k = {K_AGREE:g}): {carried}.")
    if unsplit:
        out.append(f"Not split ({len(unsplit)} MD point(s) without measured arrivals in their records): "
                   + "; ".join(unsplit) + ".")
    return out


def fed_arrivals_held(splits, k: float = K_AGREE) -> dict:
    """The fed rung's own arrival measures (``fed_arrivals``) against the arrivals it was fed
    (``arrivals``), in units of their error bars.

    Parameters
    ----------
    splits : list of dict
        The density study's split entries (``results.json`` ``density_split``).
    k : float
        The agreement threshold, in error bars.

    Returns
    -------
    dict
        ``compared`` (measures with a finite error bar), ``within`` (those within ``k``) and
        ``deviations``, a list of (label, deviation in error bars).
    """
    devs = []
    for sp in splits:
        own = sp.get("fed_arrivals") or {}
        for key, want in sp["arrivals"].items():
            got, err = own.get(key), own.get(f"{key}_err")
            if got is None or not err or not math.isfinite(got) or not math.isfinite(err):
                continue
            devs.append((f"{scene_label(sp['scene'], density=True)} {key}", (got - want) / err))
    return {"compared": len(devs), "within": sum(abs(d) <= k for _, d in devs), "deviations": devs}


def _split_rows(splits) -> list:
    rows = []
    for sp in splits:
        a = sp["arrivals"]
        fed = f"{a['flux']:.4g}, {a['fresh_temperature']:.4g}, {a['returning_temperature']:.4g}, " \
              f"{a['returning_fraction']:.4g}"
        own = sp.get("fed_arrivals") or {}
        mine = ", ".join(f"{own[k]:.4g}({own.get(k + '_err') or 0:.1g})" if own.get(k) is not None else "-"
                         for k in ("flux", "fresh_temperature", "returning_temperature", "returning_fraction"))
        for q, name in QUANTITIES:
            rows.append([scene_label(sp["scene"], density=True), name]
                        + [_part(sp, p, q) for p in ("total",) + DENSITY_PARTS + ("remainder",)]
                        + [sp["carrier"][q], fed, mine])
    return rows


def _part(sp, part, q):
    e = (sp.get(part) or {}).get(q)
    return "-" if e is None else f"{e['value']:+.4f} ± {e['err']:.4f}"


def _values(rec) -> dict:
    """{quantity: {"value", "err"}} of a record."""
    return {q: {"value": rec[q], "err": rec.get(f"{q}_err") or 0.0} for q, _ in QUANTITIES}


def _square_rows(splits) -> list:
    rows = []
    for sp in splits:
        for q, name in QUANTITIES:
            fed = dict(sp["fed"][q], err=math.hypot(sp["fed"][q]["err"], sp["fed_input_err"][q]))
            cells = [sp["encounter"][q], fed, (sp.get("overlap_md") or {}).get(q), sp["md"][q]]
            rows.append([scene_label(sp["scene"], density=True), name]
                        + ["-" if c is None else f"{c['value']:.4f} ± {c['err']:.4f}" for c in cells])
    return rows
