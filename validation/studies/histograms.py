"""Figs 5 and 6 of the paper: the distributions of the normal velocity and of omega (DSMC),
against the Gaussian at the theory's temperature."""

from __future__ import annotations

import math

from needlebath.scene import Scene
from needlebath.validation import charts
from needlebath.validation.budget import dsmc_point, theory_point
from needlebath.validation.ladder import is_ok
from needlebath.validation.report import Figure, Table
from needlebath.validation.studies import Analysis, Rendering, Study
from needlebath.validation.studies.steady import HISTOGRAM_ALPHAS

ORDER = 20
SUMMARY = {}
#: (histogram, axis label, the temperature that is its variance, figure number)
VARIABLES = (("v_normal", "normal velocity v·u_perp / sqrt(T/M)", "gamma_T", 5),
             ("omega", "angular velocity omega / sqrt(T/I)", "gamma_R", 6))


def studies(b) -> list[Study]:
    """The points of Figs 5 and 6: the contact DSMC with histograms and the theory, at each alpha
    of :data:`~needlebath.validation.studies.steady.HISTOGRAM_ALPHAS` (M = m, I = 1/12).

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`): collisions,
        replicas and grids.

    Returns
    -------
    list of Study
        One study, ``fig56``.
    """
    pts = [dsmc_point(Scene(restitution=a, inertia=1 / 12), b, histograms=True) for a in HISTOGRAM_ALPHAS]
    pts += [theory_point(Scene(restitution=a, inertia=1 / 12)) for a in HISTOGRAM_ALPHAS]
    return [Study("fig56", "Figs. 5, 6: distributions of the normal velocity and of omega (DSMC)",
                  "histograms", tuple(pts), {"alphas": HISTOGRAM_ALPHAS})]


def omega_in_reduced_units(h, scene, gamma_R):
    """Express an omega histogram in units of sqrt(T/I), so that its variance is gamma_R.

    Histograms record omega itself (``needlebath.result.Histogram``: variance gamma_R T/I).

    Parameters
    ----------
    h : dict
        The histogram's dict: ``edges``, ``density``, ``error`` and optionally ``variance``
        (``{"value", "error"}``).
    scene : Scene
        The scene, for the needle's inertia I (M L^2) and the bath temperature T.
    gamma_R : float or None
        The theory's gamma_R (not used in the conversion).

    Returns
    -------
    dict
        A copy of ``h`` with the edges scaled by sqrt(I/T), the densities and their errors by
        sqrt(T/I), and the variance by I/T.
    """
    scale = math.sqrt(scene.inertia / scene.temperature)  # omega -> omega sqrt(I/T)
    out = dict(h)
    out["edges"] = [e * scale for e in h["edges"]]
    out["density"] = [d / scale for d in h["density"]]
    out["error"] = [e / scale for e in h["error"]]
    v = h.get("variance") or {}
    if v.get("value") is not None:
        out["variance"] = {"value": v["value"] * scale ** 2, "error": (v.get("error") or 0.0) * scale ** 2}
    return out


def analyse(st, get) -> Analysis:
    """The measured distributions of the normal velocity and of omega, and their moments, against
    the theory's temperatures.

    Parameters
    ----------
    st : Study
        The study (one of :func:`studies`).
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``numbers``: ``curves`` (variable -> list of :func:`~needlebath.validation.charts.histogram`
        curves, omega in units of sqrt(T/I), the theory's gamma as the variance) and ``moments``
        (per DSMC point and variable: measured variance, theory, excess kurtosis).
    """
    theo = {p.scene.restitution: get(p) for p in st.points if p.method == "theory"}
    curves, moments = {}, []
    for var, _, q, _ in VARIABLES:
        curves[var] = []
        for p in st.points:
            if p.method != "dsmc":
                continue
            r = get(p)
            if not is_ok(r) or not r.get("histograms") or var not in r["histograms"]:
                continue
            h = dict(r["histograms"][var])
            t = theo.get(p.scene.restitution)
            var_theory = t[q] if is_ok(t) else None
            if var == "omega":
                h = omega_in_reduced_units(h, p.scene, var_theory)
            curves[var].append({"label": f"alpha={p.scene.restitution:g}", "edges": h["edges"],
                                "density": h["density"], "error": h["error"], "variance": var_theory})
            moments.append({"restitution": p.scene.restitution, "variable": var, "variance": h.get("variance") or {},
                            "theory": var_theory, "excess_kurtosis": h.get("excess_kurtosis") or {}})
    return Analysis(numbers={"curves": curves, "moments": moments})


def render(st, a) -> Rendering:
    """Figs 5 and 6 (log-scale distributions against the Gaussian) and the table of moments.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        The figures ``fig5.png`` and ``fig6.png`` (those with curves) and the table of the
        measured variance and excess kurtosis.
    """
    figs = []
    for var, xlabel, _, fig_no in VARIABLES:
        curves = a.numbers["curves"][var]
        if curves:
            ax = charts.histogram(curves, xlabel=xlabel)
            ax.set_title(f"Fig. {fig_no}: distribution of {var} (DSMC, M = m, I = 1/12)", fontsize=10)
            figs.append(Figure(f"fig{fig_no}.png", charts.png_bytes(ax),
                               f"Fig. {fig_no}: DSMC {var} distribution (solid, log scale) against the Gaussian at the "
                               f"theory's temperature (dashed); look at the tails, where a Gaussian parabola and the "
                               f"data part."))
    rows = []
    for m in a.numbers["moments"]:
        mv, kv = m["variance"], m["excess_kurtosis"]
        rows.append([f"alpha={m['restitution']:g}", m["variable"],
                     f"{mv.get('value', float('nan')):.4f} ± {mv.get('error', float('nan')):.4f}",
                     "-" if m["theory"] is None else f"{m['theory']:.4f}",
                     f"{kv.get('value', float('nan')):+.4f} ± {kv.get('error', float('nan')):.4f}"])
    table = Table(["alpha", "variable", "measured variance (units T/M or T/I)", "theory (gamma)",
                   "excess kurtosis (0 for a Gaussian)"], rows, "Variance and excess kurtosis of the measured distributions")
    return Rendering(tables=[table], figures=figs)
