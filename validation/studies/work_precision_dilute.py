"""Speed against accuracy in a dilute bath: every rung against a high-precision encounter
limit, the truth the MD converges to as n L^2 -> 0; which method reaches 1 % and 0.1 % for
the least CPU."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, encounter_point, md_point, theory_point
from needlebath.validation.ladder import QUANTITIES, RUNG_LABEL, RUNGS, is_ok
from needlebath.validation.points import rung
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import cpu_seconds, repeats

ORDER = 70
SUMMARY = {"work_precision_dilute": {}}
#: Relative errors (RMS over runs, worse of gamma_T and gamma_R) a method is asked to reach.
TARGETS = (0.01, 0.001)


def studies(b) -> list[Study]:
    """The dilute bath's speed-against-accuracy points (alpha = ``wp_dilute_alpha``, M = m,
    I = 1/12): the theory, a high-precision encounter DSMC (the reference), and ``wp_repeats``
    independent runs of the exact contact DSMC, the encounter DSMC, and the MD at
    ``wp_dilute_density``, at each of their collision counts.

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``work_precision_dilute``.
    """
    s = Scene(restitution=b.wp_dilute_alpha, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    sd = dataclasses.replace(s, density=b.wp_dilute_density)
    pts = [theory_point(s), encounter_point(s, b, collisions=b.wp_enc_reference, replicas=max(8, b.enc_replicas))]
    pts += [dsmc_point(s, b, collisions=c, rate="exact", repeat=k) for c in b.wp_dilute_dsmc
            for k in range(b.wp_repeats)]
    pts += [encounter_point(s, b, collisions=c, repeat=k) for c in b.wp_enc for k in range(b.wp_repeats)]
    pts += [md_point(sd, b, collisions=c, repeat=k) for c in b.wp_dilute_md for k in range(b.wp_repeats)]
    return [Study("work_precision_dilute", f"Speed against accuracy in a dilute bath (n L^2 = "
                  f"{b.wp_dilute_density:g}): every method against a high-precision encounter limit "
                  f"(alpha = {b.wp_dilute_alpha:g}, M = m, I = 1/12)", "work_precision_dilute", tuple(pts),
                  {"reference_collisions": b.wp_enc_reference, "density": b.wp_dilute_density,
                   "restitution": b.wp_dilute_alpha})]


def analyse(st, get) -> Analysis:
    """Each rung's relative error against the encounter reference at each cost, and which reaches
    each of :data:`TARGETS` for the least CPU, measured and extrapolated as 1/sqrt(CPU).

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``reference`` (None when it has no result), ``rungs`` (rung -> one
        entry per collision count), ``winners`` and ``extrapolated`` per target, the
        reference's collisions, density and restitution; ``summary``:
        ``work_precision_dilute``.
    """
    ref_n = st.meta["reference_collisions"]
    ref_p = next(p for p in st.points if rung(p) == "encounter" and p.opts.get("collisions") == ref_n)
    ref = get(ref_p)
    if not is_ok(ref):
        return Analysis(numbers={"reference": None}, summary={"work_precision_dilute": {}})
    levels = repeats(st, get, ref_p, rung)
    order = {r: i for i, r in enumerate(RUNGS)}
    agg = {}
    for (r, coll), recs in sorted(levels.items(), key=lambda kv: (order[kv[0][0]], kv[0][1])):
        entry = {"rung": r, "collisions": coll or None, "repeats": len(recs),
                 "cpu_seconds": float(np.mean([cpu_seconds(x) for x in recs]))}
        for q, _ in QUANTITIES:
            d = np.array([x[q] - ref[q] for x in recs]) / ref[q]
            e = np.array([x.get(f"{q}_err") or 0.0 for x in recs]) / ref[q]
            bias_err = math.hypot(float(np.sqrt(np.mean(e ** 2)) / math.sqrt(len(recs))),
                                  (ref.get(f"{q}_err") or 0.0) / ref[q])
            entry[q] = {"rms_rel_error": float(np.sqrt(np.mean(d ** 2))), "rel_error_bar": float(np.mean(e)),
                        "rel_bias": float(np.mean(d)), "rel_bias_err": bias_err}
        entry["worst_rms_rel_error"] = max(entry[q]["rms_rel_error"] for q, _ in QUANTITIES)
        agg.setdefault(r, []).append(entry)
    winners = {}
    for target in TARGETS:
        best = None
        for r, es in agg.items():
            for e in es:
                if e["worst_rms_rel_error"] <= target and (best is None or e["cpu_seconds"] < best["cpu_seconds"]):
                    best = e
        winners[target] = best
    extrapolated = {}
    for target in winners:
        best = None
        for r, es in agg.items():
            last = es[-1]
            bar = max(last[q]["rel_error_bar"] for q, _ in QUANTITIES)
            floor = max(abs(last[q]["rel_bias"]) - 2 * last[q]["rel_bias_err"] for q, _ in QUANTITIES)
            if bar > 0 and floor < target:  # no bias floor above the target at 2 error bars
                cpu = last["cpu_seconds"] * (bar / target) ** 2
                if best is None or cpu < best[1]:
                    best = (r, cpu)
        extrapolated[target] = best
    summary = {"reference": {q: ref[q] for q in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err")},
               "levels": [e for es in agg.values() for e in es],
               "least_cpu": {f"{100 * t:g}%": (None if w is None else {"rung": w["rung"], "collisions": w["collisions"],
                                                                       "cpu_seconds": w["cpu_seconds"]})
                             for t, w in winners.items()},
               "extrapolated_cpu_seconds": {f"{100 * t:g}%": (None if x is None else {"rung": x[0], "cpu_seconds": x[1]})
                                            for t, x in extrapolated.items()}}
    return Analysis(numbers={"reference": ref, "reference_collisions": ref_n, "rungs": agg, "winners": winners,
                             "extrapolated": extrapolated, "density": st.meta["density"],
                             "restitution": st.meta["restitution"]},
                    summary={"work_precision_dilute": summary})


def render(st, a) -> Rendering:
    """The dilute work-precision chart of γT and γR, the winners per target and the table.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The text, the table and the figure ``work_precision_dilute.png``; only a line of
        text when the reference is missing.
    """
    n = a.numbers
    ref = n["reference"]
    if ref is None:
        return Rendering(text=["the high-precision encounter reference is missing: no chart against the dilute limit"])
    agg, winners, ref_n = n["rungs"], n["winners"], n["reference_collisions"]
    fig, axes = charts.new_figure(1, 2, size=(13, 5.8))
    for j, (q, qname) in enumerate(QUANTITIES):
        series = {RUNG_LABEL[r] + (f" (n L^2 = {n['density']:g})" if r == "md" else ""):
                  {"cpu": [max(e["cpu_seconds"], 1e-6) for e in es],
                   "abs_error": [100 * e[q]["rms_rel_error"] for e in es],
                   "error_bar": [100 * e[q]["rel_error_bar"] for e in es]} for r, es in agg.items()}
        ax = charts.work_precision(series, quantity=q, ax=axes[0, j], targets=(1.0, 0.1), unit="%")
        ax.axhline(100 * (ref.get(f"{q}_err") or 0.0) / ref[q], color="tab:green", lw=1, ls="-.",
                   label=f"reference error bar ({ref_n:.0e} encounters)")
        for target, w in winners.items():
            if w is not None:
                ax.annotate(f"{100 * target:g} %: {RUNG_LABEL[w['rung']]}", (max(w["cpu_seconds"], 1e-6),
                            100 * w[q]["rms_rel_error"]), xytext=(8, -12 if target < 0.01 else 8),
                            textcoords="offset points", fontsize=7, color="tab:purple",
                            arrowprops=dict(arrowstyle="->", color="tab:purple", lw=0.6))
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
        ax.set_title(f"{q}: error against the encounter limit (n L^2 = {n['density']:g}, "
                     f"alpha = {n['restitution']:g}, M = m)", fontsize=9)
    rows, text = [], []
    for r, es in agg.items():
        for e in es:
            cells = [RUNG_LABEL[r], f"{e['collisions']:.0e}" if e["collisions"] else "-", str(e["repeats"]),
                     f"{e['cpu_seconds']:.3g}"]
            for q, _ in QUANTITIES:
                g = e[q]
                cells += [f"{100 * g['rms_rel_error']:.3f}", f"{100 * g['rel_error_bar']:.3f}",
                          f"{100 * g['rel_bias']:+.3f} ± {100 * g['rel_bias_err']:.3f}"]
            rows.append(cells)
        last = es[-1]
        floor = ", ".join(f"{name} {100 * last[q]['rel_bias']:+.2f} ± {100 * last[q]['rel_bias_err']:.2f} %"
                          for q, name in QUANTITIES)
        text.append(f"{RUNG_LABEL[r]} ({last['cpu_seconds']:.3g} CPU s per run): mean error {floor}.")
    for target, w in winners.items():
        x = n["extrapolated"][target]
        guess = ("" if x is None else f" Extrapolated from the largest runs' error bars (∝ CPU^-1/2, no bias floor "
                 f"above {100 * target:g} % at 2 error bars): {RUNG_LABEL[x[0]]}, about {x[1]:.2g} CPU s per run.")
        text.append(f"Reaches {100 * target:g} % (RMS over runs, γT and γR) for the least CPU: "
                    + (f"no method at this budget.{guess}" if w is None else
                       f"{RUNG_LABEL[w['rung']]}" + (f" at {w['collisions']:.0e} collisions" if w["collisions"] else "")
                       + f", {w['cpu_seconds']:.3g} CPU s per run."))
    figure = Figure("work_precision_dilute.png", charts.png_bytes(fig),
                    "RMS relative error over independent runs against CPU seconds, measured against a high-precision "
                    "encounter DSMC (the exact dilute limit, the truth the MD approaches as n L^2 -> 0). The theory "
                    "(one point) and the contact DSMC flatten at their floors, the Gaussian ansatz plus the single-contact "
                    "collision; the encounter DSMC falls along 1/sqrt(CPU); the MD converges to the limit plus its "
                    "density correction. Purple: which method reaches 1 % and 0.1 % for the least CPU.")
    table = Table(["method", "collisions", "runs", "CPU s per run", "RMS |ΔγT| (%)", "γT error bar (%)",
                   "mean ΔγT (%)", "RMS |ΔγR| (%)", "γR error bar (%)", "mean ΔγR (%)"], rows,
                  f"Against the encounter limit, {ref_n:.0e} encounters: γT = {ref['gamma_T']:.5f} ± "
                  f"{ref.get('gamma_T_err') or 0:.5f}, γR = {ref['gamma_R']:.5f} ± {ref.get('gamma_R_err') or 0:.5f}; "
                  f"errors relative to it, the mean's error combines the runs' and the reference's")
    return Rendering(text=text, tables=[table], figures=[figure])
