"""The paper's frozen-rate DSMC against the exact (thinning) one, by bath density.

In the exact equation the density only sets the time scale, so the exact DSMC must not
depend on it; the frozen rate (waiting time from the rate at the start of the flight) has
an error that grows as the needle turns more between collisions.
"""

from __future__ import annotations

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, theory_point
from needlebath.validation.ladder import K_AGREE, compare, is_ok
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study

ORDER = 50
SUMMARY = {}
#: The rates compared, and the label of each in the chart.
RATES = (("exact", "dsmc"), ("frozen", "dsmc frozen"))


def studies(b) -> list[Study]:
    """The frozen-rate study's points: the theory at alpha = 0.5, and the exact and the frozen-rate
    contact DSMC at each of the budget's densities.

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``frozen``.
    """
    pts = [theory_point(Scene(restitution=0.5))]
    for n in b.densities:
        for rate, _ in RATES:
            pts.append(dsmc_point(Scene(restitution=0.5, density=n), b, rate=rate))
    return [Study("frozen", "Frozen-rate DSMC (the paper's algorithm) against the exact one, by bath density",
                  "frozen", tuple(pts), {"restitution": 0.5})]


def analyse(st, get) -> Analysis:
    """Each DSMC's deviation from the theory by density, and frozen − exact at each density.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``series`` (rate label -> density and the deviations of gamma_T and
        gamma_R from the theory in %, with error bars) and ``frozen_minus_exact`` (per density,
        :func:`~needlebath.validation.ladder.compare` of frozen against exact for each quantity).
    """
    t = next((get(p) for p in st.points if p.method == "theory"), None)
    series = {}
    for rate, label in RATES:
        s = {"density": [], "dev_T": [], "err_T": [], "dev_R": [], "err_R": []}
        for p in st.points:
            if p.method != "dsmc" or p.opts.get("rate") != rate:
                continue
            r = get(p)
            if not (is_ok(r) and is_ok(t)):
                continue
            s["density"].append(p.scene.density)
            for q, d, e in (("gamma_T", "dev_T", "err_T"), ("gamma_R", "dev_R", "err_R")):
                s[d].append(100 * (r[q] - t[q]) / t[q])
                s[e].append(100 * (r.get(f"{q}_err") or 0.0) / t[q])
        if s["density"]:
            series[label] = s
    by_n = {}
    for p in st.points:
        if p.method == "dsmc":
            by_n.setdefault(p.scene.density, {})[p.opts.get("rate")] = get(p)
    pairs = []
    for n in sorted(by_n):
        e, f = by_n[n].get("exact"), by_n[n].get("frozen")
        if is_ok(e) and is_ok(f):
            pairs.append({"density": n, **{q: compare(f, e, q) for q in ("gamma_T", "gamma_R")}})
    return Analysis(numbers={"series": series, "frozen_minus_exact": pairs})


def render(st, a) -> Rendering:
    """The frozen-rate chart and the table of frozen − exact by density.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The figure ``frozen_rate.png`` (when any DSMC has a result) and the table, with
        the differences in % and in combined error bars.
    """
    figs = []
    if a.numbers["series"]:
        ax = charts.frozen_rate(a.numbers["series"])
        ax.set_title(st.title + " (alpha = 0.5, M = m)", fontsize=9)
        figs.append(Figure("frozen_rate.png", charts.png_bytes(ax),
                           "Deviation from the theory of the exact (thinning) DSMC and of the paper's frozen-rate "
                           "variant; the exact one must not depend on n L^2, look at how far the frozen one drifts."))
    rows = []
    for c in a.numbers["frozen_minus_exact"]:
        row = [f"{c['density']:g}"]
        for q in ("gamma_T", "gamma_R"):
            diff, err, dev, rel = c[q]
            row.append(f"{100 * rel:+.2f}% ({dev:+.1f}σ)")
        row.append("agree" if all(abs(c[q][2]) <= K_AGREE for q in ("gamma_T", "gamma_R")) else "differ")
        rows.append(row)
    return Rendering(tables=[Table(["n L^2", "frozen - exact γT", "frozen - exact γR", f"within k={K_AGREE:g}"], rows,
                                   "Frozen-rate DSMC against exact DSMC at the same density (combined error bars)")],
                     figures=figs)
