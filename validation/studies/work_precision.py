"""Speed against accuracy, the Gaussian ansatz: the theory and the DSMC (exact and frozen
rate) against a high-precision contact DSMC, RMS error over independent runs against CPU."""

from __future__ import annotations

import math

import numpy as np

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, theory_point
from needlebath.validation.ladder import is_ok
from needlebath.validation.points import Point
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies._common import cpu_seconds, repeats

ORDER = 60
SUMMARY = {"work_precision": []}


def studies(b) -> list[Study]:
    """The Gaussian ansatz's speed-against-accuracy points (alpha = 0.5, M = m, I = 1/12): the
    theory, a high-precision exact contact DSMC (the reference, ``wp_reference`` collisions),
    and ``wp_repeats`` independent exact and frozen-rate DSMC runs at each of ``wp_dsmc``.

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``work_precision``.
    """
    s = Scene(restitution=0.5, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    pts = [theory_point(s), Point.make("dsmc", s, collisions=b.wp_reference, replicas=max(8, b.dsmc_replicas),
                                       rate="exact")]
    # repeats differ only by their ``repeat`` option, hence by their seeds
    pts += [dsmc_point(s, b, collisions=c, rate=rate, repeat=k) for c in b.wp_dsmc for rate in ("exact", "frozen")
            for k in range(b.wp_repeats)]
    return [Study("work_precision", "Speed against accuracy, the Gaussian ansatz: theory and DSMC against "
                  "a high-precision contact DSMC (alpha = 0.5, M = m, I = 1/12)",
                  "work_precision", tuple(pts), {"reference_collisions": b.wp_reference})]


def _variant(p) -> str:
    if p.method in ("theory", "md"):
        return p.method
    return "dsmc" if p.opts.get("rate") == "exact" else "dsmc frozen"


def analyse(st, get) -> Analysis:
    """Each variant's error against the reference at each cost: RMS error over the repeats, mean
    error bar, bias with its error, and how the error bar falls with CPU time.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``reference`` (None when it has no result) and ``variants`` (label ->
        one entry per collision count); ``summary``: ``work_precision``, every entry.
    """
    ref_p = next(p for p in st.points if p.method == "dsmc" and p.opts["collisions"] == st.meta["reference_collisions"])
    ref = get(ref_p)
    if not is_ok(ref):
        return Analysis(numbers={"reference": None}, summary={"work_precision": []})
    levels = repeats(st, get, ref_p, _variant)
    agg = {}
    for (label, coll), recs in sorted(levels.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        entry = {"variant": label, "collisions": coll or None, "repeats": len(recs),
                 "cpu_seconds": float(np.mean([cpu_seconds(r) for r in recs]))}
        for q in ("gamma_T", "gamma_R"):
            d = np.array([r[q] - ref[q] for r in recs])
            e = np.array([r.get(f"{q}_err") or 0.0 for r in recs])
            mean_err = math.hypot(float(np.sqrt(np.mean(e ** 2)) / math.sqrt(len(recs))), ref.get(f"{q}_err") or 0.0)
            entry[q] = {"rms_error": float(np.sqrt(np.mean(d ** 2))), "error_bar": float(np.mean(e)),
                        "bias": float(np.mean(d)), "bias_err": mean_err,
                        "bias_sigma": float(np.mean(d) / mean_err) if mean_err > 0 else math.inf}
        agg.setdefault(label, []).append(entry)
    for es in agg.values():  # how each variant's error bar falls with its cost
        cpu = np.array([e["cpu_seconds"] for e in es])
        bars = np.array([math.hypot(e["gamma_T"]["error_bar"], e["gamma_R"]["error_bar"]) for e in es])
        good = (cpu > 0) & (bars > 0)
        if good.sum() >= 2:
            fit = float(np.polyfit(np.log(cpu[good]), np.log(bars[good]), 1)[0])
            for e in es:
                e["error_bar_slope"] = fit
    reference = {"collisions": ref["collisions"], **{k: ref[k] for k in ("gamma_T", "gamma_T_err", "gamma_R",
                                                                         "gamma_R_err")}}
    levels = [e for es in agg.values() for e in es]
    return Analysis(numbers={"reference": reference, "variants": agg}, summary={"work_precision": levels})


def render(st, a) -> Rendering:
    """The work-precision chart of γT and γR and the table of errors and biases.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The text on bias floors, the table and the figure ``work_precision.png``; only a
        line of text when the reference is missing.
    """
    ref, agg = a.numbers["reference"], a.numbers.get("variants")
    if ref is None:
        return Rendering(text=["the high-precision DSMC reference is missing: no work-precision chart"])
    fig, axes = charts.new_figure(1, 2, size=(12.5, 5.6))
    for j, q in enumerate(("gamma_T", "gamma_R")):
        series = {label: {"cpu": [max(e["cpu_seconds"], 1e-6) for e in es],
                          "abs_error": [e[q]["rms_error"] for e in es],
                          "error_bar": [e[q]["error_bar"] for e in es]} for label, es in agg.items()}
        ax = charts.work_precision(series, quantity=q, ax=axes[0, j])
        ax.axhline(ref.get(f"{q}_err") or 0.0, color="tab:green", lw=1, ls="-.",
                   label=f"reference error bar ({ref['collisions']:.0e} collisions)")
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
        ax.set_title(f"{q}: speed against accuracy (alpha=0.5, M=m)", fontsize=10)
    rows, text = [], []
    for label, es in agg.items():
        for e in es:
            cells = [label, f"{e['collisions']:.0e}" if e["collisions"] else "-", str(e["repeats"]),
                     f"{e['cpu_seconds']:.3g}"]
            for q in ("gamma_T", "gamma_R"):
                g = e[q]
                cells += [f"{g['rms_error']:.2e}", f"{g['error_bar']:.1e}",
                          f"{g['bias']:+.2e} ± {g['bias_err']:.1e} ({g['bias_sigma']:+.1f}σ)"]
            rows.append(cells)
        last = es[-1]
        slope = f"; its error bar falls as CPU^{last['error_bar_slope']:.2f}" if "error_bar_slope" in last else ""
        bias = ", ".join(f"{name} {last[q]['bias']:+.2e} ± {last[q]['bias_err']:.1e} ({last[q]['bias_sigma']:+.1f}σ)"
                         for q, name in (("gamma_T", "γT"), ("gamma_R", "γR")))
        where = "theory" if label == "theory" else f"{label} at {last['collisions']:.0e} collisions"
        text.append(f"{where} ({last['cpu_seconds']:.3g} CPU s per run): bias {bias}{slope}.")
    figure = Figure("work_precision.png", charts.png_bytes(fig),
                    "RMS |error| over independent runs against CPU seconds, measured against a high-precision exact "
                    "DSMC; statistical errors fall along the grey 1/sqrt(cost) slope, a curve that flattens has hit "
                    "its bias floor (the theory is a single point: its bias).")
    table = Table(["variant", "collisions", "runs", "CPU s per run", "RMS |ΔγT|", "γT error bar", "mean ΔγT (bias)",
                   "RMS |ΔγR|", "γR error bar", "mean ΔγR (bias)"], rows,
                  f"Against the reference DSMC, {ref['collisions']:.0e} collisions: γT = {ref['gamma_T']:.5f} ± "
                  f"{ref['gamma_T_err']:.5f}, γR = {ref['gamma_R']:.5f} ± {ref['gamma_R_err']:.5f}; the bias is the mean "
                  f"difference over the runs, its σ combines their error bars and the reference's")
    return Rendering(text=["Bias floors and convergence: " + " ".join(text)], tables=[table], figures=[figure])
