"""All the plotting of needlebath (matplotlib, Agg backend).

Every function takes ``ax=None`` (a new figure is made when None) and returns the Axes it
drew on; none of them computes physics, they draw what the records hold. Units: the
temperature ratios are dimensionless; time is in L sqrt(M/T); CPU time in seconds.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")  # no display: files and reports only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

__all__ = ["temperatures", "residuals", "ladder_residuals", "histogram", "density_breakdown",
           "contact_diagnostics", "relaxation", "frozen_rate", "work_precision", "stability_map",
           "value_map", "verdict_grid", "verdict_limit", "VERDICT_LINEAR", "png_bytes", "new_figure", "CATEGORIES", "STYLE"]

_CONTACT = dict(color="tab:blue", marker="o")
_ENCOUNTER = dict(color="tab:green", marker="D")
_MD = dict(color="tab:red", marker="^")
#: One look per rung of the ladder (and per variant), whatever name a chart is given.
STYLE = {
    "theory": dict(color="black", marker="*"),
    "dsmc": _CONTACT, "contact DSMC": _CONTACT,
    "dsmc frozen": dict(color="tab:orange", marker="s"),
    "encounter": _ENCOUNTER, "encounter DSMC": _ENCOUNTER,
    "md": _MD, "MD": _MD,
    # the neighbouring pairs of the ladder (residual panels)
    "Gaussian ansatz": dict(color="tab:blue", marker="o"),
    "recollisions": dict(color="tab:green", marker="D"),
    "density": dict(color="tab:red", marker="^"),
}


def _style(label):
    """The look of a series: its label, or the longest STYLE key the label starts with."""
    if label in STYLE:
        return STYLE[label]
    for key in sorted(STYLE, key=len, reverse=True):
        if str(label).startswith(key):
            return STYLE[key]
    return {"color": None, "marker": "d"}

#: Stability-map categories: (code, colour, legend text).
CATEGORIES = (
    ("converges", "#4daf4a", "converges: agrees with its reference within k error bars"),
    ("biased", "#ffd92f", "biased: departs from its reference beyond k error bars"),
    ("slow", "#80b1d3", "slow: error bar above target, or time limit hit"),
    ("stall", "#e41a1c", "fails: stall (event loop stopped advancing)"),
    ("collapse", "#984ea3", "fails: inelastic collapse"),
    ("no root", "#a65628", "fails: no root (the equation has no solution found)"),
    ("error", "#999999", "fails: other error"),
    ("missing", "#ffffff", "not run (left out, or no record)"),
)


def new_figure(nrows=1, ncols=1, *, height_ratios=None, size=(6.4, 4.4)):
    """A new figure with a grid of Axes (constrained layout).

    Parameters
    ----------
    nrows, ncols : int
        The grid's rows and columns.
    height_ratios : sequence of float, optional
        Relative heights of the rows.
    size : (float, float)
        Figure size in inches (width, height).

    Returns
    -------
    tuple of (matplotlib.figure.Figure, numpy.ndarray)
        The figure and its Axes, an array of shape (nrows, ncols) even for one.
    """
    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained",
                             gridspec_kw={"height_ratios": height_ratios} if height_ratios else None)
    return fig, axes


def _ax(ax):
    if ax is None:
        _, axes = new_figure()
        ax = axes[0, 0]
    return ax


def png_bytes(fig_or_ax, dpi=110) -> bytes:
    """The PNG image of a figure; the figure is closed.

    Parameters
    ----------
    fig_or_ax : matplotlib.figure.Figure or matplotlib.axes.Axes
        The figure, or an Axes of it.
    dpi : int
        Resolution in dots per inch.

    Returns
    -------
    bytes
        The PNG file's content (tight bounding box).
    """
    fig = fig_or_ax.figure if hasattr(fig_or_ax, "figure") and not isinstance(fig_or_ax, plt.Figure) else fig_or_ax
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _arr(values):
    return np.array([np.nan if v is None else float(v) for v in values], dtype=float)


def temperatures(x, theory_curve, series, *, xlabel, xlog=False, ax=None, title=None):
    """gamma_T (filled markers, solid theory) and gamma_R (open markers, dashed) against x.

    Parameters
    ----------
    x : str
        Unused label key (kept for symmetry with residuals).
    theory_curve : dict or None
        ``{"x": array, "gamma_T": array, "gamma_R": array}`` (dense theory line).
    series : dict
        ``label -> {"x", "gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"}`` (arrays).
    xlabel : str
        The x axis' label.
    xlog : bool
        Whether the x axis is logarithmic.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    title : str, optional
        The panel's title.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    if theory_curve is not None:
        ax.plot(theory_curve["x"], theory_curve["gamma_T"], "-", color="black", lw=1.2, label="theory gamma_T")
        ax.plot(theory_curve["x"], theory_curve["gamma_R"], "--", color="black", lw=1.2, label="theory gamma_R")
    for label, s in series.items():
        st = _style(label)
        xs = _arr(s["x"])
        ax.errorbar(xs, _arr(s["gamma_T"]), yerr=_arr(s["gamma_T_err"]), ls="none", marker=st.get("marker", "o"),
                    color=st["color"], ms=5, capsize=2, label=f"{label} gamma_T")
        ax.errorbar(xs, _arr(s["gamma_R"]), yerr=_arr(s["gamma_R_err"]), ls="none", marker=st.get("marker", "o"),
                    mfc="white", color=st["color"], ms=5, capsize=2, label=f"{label} gamma_R")
    if xlog:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("temperature ratio gamma (dimensionless)")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def residuals(series, *, xlabel, k=3.0, xlog=False, ax=None):
    """Deviation from the theory in units of the error bar, (x - theory)/err, with a +-k band.

    Parameters
    ----------
    series : dict
        ``label -> {"x", "dev_T", "dev_R"}``: the deviations of gamma_T (filled markers) and
        gamma_R (open markers) in error bars.
    xlabel : str
        The x axis' label.
    k : float
        Half-width of the grey band, in error bars.
    xlog : bool
        Whether the x axis is logarithmic.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    ax.axhspan(-k, k, color="0.9", label=f"|dev| <= {k:g} error bars")
    ax.axhline(0, color="black", lw=0.8)
    for label, s in series.items():
        st = _style(label)
        xs = _arr(s["x"])
        ax.plot(xs, _arr(s["dev_T"]), ls="none", marker=st.get("marker", "o"), color=st["color"],
                label=f"{label} gamma_T")
        ax.plot(xs, _arr(s["dev_R"]), ls="none", marker=st.get("marker", "o"), mfc="white", color=st["color"],
                label=f"{label} gamma_R")
    if xlog:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("(x - theory) / error bar")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    return ax


def histogram(curves, *, xlabel, ax=None, log=True):
    """Measured distributions (with error bars) against N(0, theory variance) (dashed).

    Parameters
    ----------
    curves : list of dict
        ``{"label", "edges", "density", "error", "variance"}``: bin edges, probability density
        per bin and its error bar, and ``variance``, the theory's variance of the variable in
        the histogram's units (no Gaussian drawn when it is missing or 0).
    xlabel : str
        The x axis' label (the variable and its units).
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    log : bool
        Whether the density axis is logarithmic (five decades below the highest bin).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    for i, c in enumerate(curves):
        edges = np.asarray(c["edges"], float)
        centres = 0.5 * (edges[1:] + edges[:-1])
        dens = np.asarray(c["density"], float)
        err = np.asarray(c["error"], float)
        color = f"C{i}"
        ax.errorbar(centres, dens, yerr=err, ls="-", lw=0.8, color=color, ms=0, capsize=0,
                    label=f"{c['label']} (simulation)")
        if c.get("variance"):
            xs = np.linspace(edges[0], edges[-1], 400)
            var = float(c["variance"])
            ax.plot(xs, np.exp(-xs ** 2 / (2 * var)) / np.sqrt(2 * np.pi * var), "--", color=color,
                    label=f"{c['label']} Gaussian, theory variance {var:.3f}")
    if log:
        ax.set_yscale("log")
        top = max((np.nanmax(np.asarray(c["density"], float)) for c in curves), default=1.0)
        ax.set_ylim(top * 1e-5, top * 2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("probability density")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax


def ladder_residuals(series, *, quantity, xlabel, xlog=False, ax=None, legend=True):
    """Each rung of the ladder minus the rung before it, in % with one error bar, against x.

    Series are nudged apart along x so their bars stay readable.

    Parameters
    ----------
    series : dict
        ``label -> {"x", "rel", "rel_err"}`` (percent of the lower rung's value); the labels
        name the approximation the pair isolates (``Gaussian ansatz``, ``recollisions``,
        ``density``).
    quantity : str
        The quantity's name in the y label (e.g. ``γT``).
    xlabel : str
        The x axis' label.
    xlog : bool
        Whether the x axis is logarithmic.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    legend : bool
        Whether to draw the legend.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    ax.axhline(0, color="black", lw=0.8)
    n = max(len(series), 1)
    for i, (label, s) in enumerate(series.items()):
        st = _style(label)
        xs = _arr(s["x"])
        shift = (i - (n - 1) / 2) * 0.012
        xs = xs * (1 + 4 * shift) if xlog else xs + shift
        ax.errorbar(xs, _arr(s["rel"]), yerr=_arr(s["rel_err"]), ls="none", marker=st.get("marker", "o"),
                    color=st["color"], ms=4, capsize=2, label=label)
    if xlog:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"Δ{quantity} from rung below (%)")
    if legend and series:
        ax.legend(fontsize=6.5, ncol=1, loc="best")
    ax.grid(alpha=0.3)
    return ax


def density_breakdown(md, *, quantity, encounter=None, contact=None, theory=None, overlap_density=None,
                      fit=None, ax=None, title=None, legend=True):
    """MD gamma against n L^2 with its dilute limit, the paper's equation and the density fit.

    Parameters
    ----------
    md : dict
        ``{"density", "value", "err"}`` (arrays), the MD at each bath density n L^2.
    quantity : str
        ``gamma_T`` or ``gamma_R`` (dimensionless).
    encounter, contact : (value, err) or None
        The encounter DSMC (the exact dilute limit, a band of one error bar) and the contact
        DSMC (the paper's equation, a hatched band).
    theory : float or None
        The Gaussian theory (dashed line).
    overlap_density : float or None
        The encounter solver's ``overlap_density`` (dotted vertical line): beyond it the
        encounters overlap.
    fit : dict or None
        ``{"intercept", "slope", "slope_err", "n_max"}``: the fitted leading density
        correction, drawn over 0 < n L^2 <= n_max.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    title : str, optional
        The panel's title.
    legend : bool
        Whether to draw the legend (below the panel).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    if encounter is not None:
        v, e = encounter
        ax.axhspan(v - e, v + e, color="tab:green", alpha=0.3, label="encounter DSMC (dilute limit) ±1 err")
        ax.axhline(v, color="tab:green", lw=0.8)
        ax.axhspan(v * 0.99, v * 1.01, facecolor="none", edgecolor="tab:green", ls=":", lw=0.6,
                   label="dilute limit ±1 %")
    if contact is not None:
        v, e = contact
        ax.axhspan(v - e, v + e, facecolor="tab:blue", alpha=0.25, hatch="///", edgecolor="tab:blue",
                   label="contact DSMC (paper's equation) ±1 err")
    if theory is not None:
        ax.axhline(theory, color="black", ls="--", lw=1, label="theory (Gaussian ansatz)")
    if md["density"]:
        ax.errorbar(_arr(md["density"]), _arr(md["value"]), yerr=_arr(md["err"]), marker="^", color="tab:red",
                    ls="none", capsize=2, label="MD at n L^2")
    if fit is not None and fit.get("slope") is not None:
        lo = min([d for d in md["density"] if d > 0] or [1e-3]) / 2
        xs = np.geomspace(lo, fit["n_max"], 50)
        ax.plot(xs, fit["intercept"] + fit["slope"] * xs, color="tab:red", lw=1, ls="-.",
                label=f"fit of the leading density correction, n L^2 <= {fit['n_max']:g}")
        ax.text(0.02, 0.03, f"slope {fit['slope']:+.4f} ± {fit['slope_err']:.4f} per unit n L^2",
                transform=ax.transAxes, fontsize=7, color="tab:red", ha="left", va="bottom")
    if overlap_density is not None and np.isfinite(overlap_density) and overlap_density > 0:
        ax.axvline(overlap_density, color="tab:purple", ls=":", lw=1.2,
                   label="overlap density of the encounter solver")
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel(f"{quantity} (dimensionless)")
    if title:
        ax.set_title(title, fontsize=9)
    if legend:
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=3)
    ax.grid(alpha=0.3)
    return ax


def contact_diagnostics(md, *, ax=None):
    """MD recollision and contact-time fractions against n L^2, with the encounter limit.

    Parameters
    ----------
    md : list of dict
        ``{"label", "density", "recollision_fraction", "contact_time_fraction"}`` and
        optionally ``"limit_recollision_fraction"`` (the encounter DSMC's, n L^2 -> 0, drawn
        as a horizontal line of the same colour).
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    drawn = False
    for i, pts in enumerate(md):
        for key, ls, name in (("recollision_fraction", "-", "recollisions / collisions"),
                              ("contact_time_fraction", ":", "time in sustained contact / time")):
            vals = _arr(pts.get(key, []))
            if len(vals) and np.isfinite(vals).any():
                ax.plot(_arr(pts["density"]), vals, ls=ls, marker="^", color=f"C{i}", label=f"{pts['label']} MD {name}")
                drawn = True
        lim = pts.get("limit_recollision_fraction")
        if lim is not None and np.isfinite(lim):
            ax.axhline(lim, color=f"C{i}", ls="--", lw=0.9, label=f"{pts['label']} encounter limit, recollisions")
            drawn = True
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel("fraction (dimensionless)")
    if not drawn:
        ax.text(0.5, 0.5, "no MD diagnostics available", ha="center", va="center", transform=ax.transAxes)
        ax.plot([], [], " ", label="(no data)")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    return ax


def relaxation(curves, *, ax=None):
    """gamma_T(t) (solid) and gamma_R(t) (dashed) per method, with error bars where stochastic.

    Parameters
    ----------
    curves : dict
        ``label -> {"times", "gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"}``, times in
        the scaled time n L^2 t (t in L sqrt(M/T)); a curve without errors is drawn as a line.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    seen = {}
    for label, c in curves.items():
        method = label.split(" (")[0]
        st = dict(_style(method))
        if seen.setdefault(method, 0):  # a further curve of one method: another marker and colour
            st["marker"] = "sdv^"[seen[method] % 4]
            st["color"] = ("tab:cyan", "tab:purple", "tab:olive")[(seen[method] - 1) % 3]
        seen[method] += 1
        t = _arr(c["times"])
        for q, ls, mfc in (("gamma_T", "-", None), ("gamma_R", "--", "white")):
            err = c.get(f"{q}_err")
            if err is None:
                ax.plot(t, _arr(c[q]), ls=ls, color=st["color"], label=f"{label} {q}")
            else:
                ax.errorbar(t, _arr(c[q]), yerr=_arr(err), ls="none", marker=st.get("marker", "o"), ms=4,
                            mfc=mfc, color=st["color"], capsize=2, label=f"{label} {q}")
    ax.set_xlabel("scaled time n L^2 t (t in units of L sqrt(M/T))")
    ax.set_ylabel("temperature ratio gamma (dimensionless)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def frozen_rate(series, *, ax=None):
    """Relative deviation from the theory (%) of exact and frozen-rate DSMC against n L^2.

    Parameters
    ----------
    series : dict
        ``label -> {"density", "dev_T", "err_T", "dev_R", "err_R"}`` in percent.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    ax.axhline(0, color="black", lw=0.8, label="theory")
    for label, s in series.items():
        st = _style(label)
        n = _arr(s["density"])
        ax.errorbar(n, _arr(s["dev_T"]), yerr=_arr(s["err_T"]), marker=st["marker"], color=st["color"],
                    ls="-", lw=0.8, capsize=2, label=f"{label} gamma_T")
        ax.errorbar(n * 1.06, _arr(s["dev_R"]), yerr=_arr(s["err_R"]), marker=st["marker"], mfc="white",
                    color=st["color"], ls="--", lw=0.8, capsize=2, label=f"{label} gamma_R")
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel("deviation from theory (%)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def work_precision(series, *, quantity, ax=None, targets=(), unit=""):
    """abs(error) of gamma against CPU seconds (log-log), with the 1/sqrt(cost) slope.

    Parameters
    ----------
    series : dict
        ``label -> {"cpu", "abs_error", "error_bar"}``; markers are the measured
        abs(x - reference), the thin line through open markers the run's own error bar.
    quantity : str
        The quantity's name in the labels.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    targets : sequence of float
        Error levels drawn as horizontal lines (e.g. 1 and 0.1 for errors in %).
    unit : str
        The unit of the errors (``"%"`` for relative errors, empty: dimensionless).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    for level in targets:
        ax.axhline(level, color="tab:purple", lw=1, ls="--", alpha=0.8, label=f"target {level:g}{unit}")
    longest = None
    for label, s in series.items():
        st = _style(label)
        cpu = np.maximum(_arr(s["cpu"]), 1e-6)
        err = _arr(s["abs_error"])
        bar = _arr(s["error_bar"])
        ax.plot(cpu, err, ls="-", marker=st.get("marker", "D"), color=st["color"] or "black",
                label=f"{label}: |{quantity} - reference|")
        if np.isfinite(bar).any() and np.nanmax(bar) > 0:
            ax.plot(cpu, bar, ls=":", marker=st.get("marker", "D"), mfc="white", color=st["color"] or "black",
                    label=f"{label}: its error bar")
            if longest is None or len(cpu) > len(longest[0]):
                longest = (cpu, bar)
    if longest is not None:
        cpu, bar = longest
        xs = np.geomspace(cpu[0], cpu[-1], 10)
        # a guide a factor 3 above the longest series' error bars, so both stay visible
        ax.plot(xs, 3 * bar[0] * np.sqrt(cpu[0] / xs), color="0.6", lw=3, alpha=0.5,
                label="guide: slope 1/sqrt(CPU time)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU time (s)")
    ax.set_ylabel(f"|{quantity} - reference| ({unit or 'dimensionless'})")
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.grid(alpha=0.3, which="both")
    return ax


def stability_map(categories, xvalues, yvalues, *, xlabel, ylabel="restitution alpha", ax=None, notes=None):
    """Coloured grid of categories, shape (len(yvalues), len(xvalues)), legend with reasons.

    Parameters
    ----------
    categories : list of list of str
        One code of :data:`CATEGORIES` per cell, rows along ``yvalues``.
    xvalues, yvalues : sequence of float
        The grid's values along x and y (tick labels).
    xlabel, ylabel : str
        The axes' labels.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    notes : list of list of str, optional
        Text written in each cell.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _ax(ax)
    codes = [c[0] for c in CATEGORIES]
    cmap = ListedColormap([c[1] for c in CATEGORIES])
    grid = np.array([[codes.index(c) for c in row] for row in categories], dtype=float)
    ax.imshow(grid, cmap=cmap, vmin=-0.5, vmax=len(codes) - 0.5, origin="lower", aspect="auto")
    ax.set_xticks(range(len(xvalues)), [f"{v:g}" for v in xvalues])
    ax.set_yticks(range(len(yvalues)), [f"{v:g}" for v in yvalues])
    if notes is not None:
        for i, row in enumerate(notes):
            for j, text in enumerate(row):
                if text:
                    ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    used = sorted({c for row in categories for c in row}, key=codes.index)
    ax.legend(handles=[Patch(facecolor=CATEGORIES[codes.index(c)][1], edgecolor="black",
                             label=CATEGORIES[codes.index(c)][2]) for c in used],
              fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax


def value_map(values, xvalues, yvalues, *, xlabel, ylabel="restitution alpha", cbar_label, notes=None,
              log=True, mark=None, mark_label=None, ax=None, vmin=None, vmax=None):
    """A grid of measured values, shape (len(yvalues), len(xvalues)), coloured on a (log) scale.

    Parameters
    ----------
    values : array_like
        One number per cell (NaN: not measured, drawn white).
    xvalues, yvalues : sequence of float
        The grid's values along x and y (tick labels).
    xlabel, ylabel : str
        The axes' labels.
    cbar_label : str
        The colour bar's label.
    notes : list of list of str, optional
        Text written in each cell (the value with its error, in % and in error bars).
    log : bool
        Whether the colour scale is logarithmic (non-positive values then drawn white).
    mark : array_like of bool, optional
        Cells outlined in black (e.g. where the paper's equation is within 1 % of its
        dilute limit).
    mark_label : str, optional
        The outlined cells' name in the legend.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure when None.
    vmin, vmax : float, optional
        The colour scale's range (default: the finite values' range).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.patches import Rectangle

    ax = _ax(ax)
    v = np.array(values, dtype=float)
    finite = v[np.isfinite(v) & ((v > 0) if log else np.isfinite(v))]
    lo = vmin if vmin is not None else (float(finite.min()) if finite.size else 1e-3)
    hi = vmax if vmax is not None else (float(finite.max()) if finite.size else 1.0)
    if hi <= lo:
        hi = lo * 10 if log else lo + 1
    norm = LogNorm(lo, hi) if log else Normalize(lo, hi)
    shown = np.where(np.isfinite(v) & ((v > 0) if log else True), v, np.nan)
    if log:
        shown = np.clip(shown, lo, hi)
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    im = ax.imshow(np.ma.masked_invalid(shown), cmap=cmap, norm=norm, origin="lower", aspect="auto")
    ax.figure.colorbar(im, ax=ax, label=cbar_label, fraction=0.05, pad=0.02)
    ax.set_xticks(range(len(xvalues)), [f"{x:.3g}" for x in xvalues])
    ax.set_yticks(range(len(yvalues)), [f"{y:g}" for y in yvalues])
    if notes is not None:
        for i, row in enumerate(notes):
            for j, text in enumerate(row):
                if text:
                    dark = np.isfinite(shown[i, j]) and norm(shown[i, j]) < 0.55
                    ax.text(j, i, text, ha="center", va="center", fontsize=6.5,
                            color="white" if dark else "black")
    handles = []
    if mark is not None:
        m = np.asarray(mark, dtype=bool)
        for i, j in zip(*np.nonzero(m)):
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="black", lw=2.2))
        handles.append(Patch(facecolor="none", edgecolor="black", lw=2.2, label=mark_label or "marked"))
    handles.append(Patch(facecolor="white", edgecolor="0.5", label="white: not measured"))
    ax.legend(handles=handles, fontsize=6.5, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


#: Steps of the verdict figures' colour range (% of the lower rung); beyond the last, colours clip
#: (the cells' texts keep the whole value).
VERDICT_STEPS = (1.0, 3.0, 10.0, 30.0)
#: Half-width (%) of the linear part of the verdict figures' symmetric log colour scale.
VERDICT_LINEAR = 0.1
_MISSING = "0.86"
#: How far a verdict cell within k error bars is washed towards white (0: not at all, 1: white).
_WASH = 0.6


def verdict_limit(values, steps=VERDICT_STEPS) -> float:
    """The half-range of a symmetric colour scale: the first step >= every finite abs(value) (%).

    Parameters
    ----------
    values : iterable of float or None
        The cells' values in % (None and non-finite values ignored).
    steps : sequence of float
        The candidate half-ranges in %, increasing.

    Returns
    -------
    float
        The first step at or above the largest abs(value); the last step when none is.
    """
    v = np.abs(np.array([x for x in values if x is not None], dtype=float))
    top = float(np.nanmax(v[np.isfinite(v)])) if np.isfinite(v).any() else 0.0
    return next((s for s in steps if s >= top), steps[-1])


def _cell_text(c) -> str:
    """``+1.23% 4.1σ``: the difference and its size in combined error bars, ``≈`` first when within k."""
    value = f"{c.value:+.2f}%" if abs(round(c.value, 2)) < 10 else f"{c.value:+.1f}%"
    sigma = f"{abs(c.sigma):.1f}σ" if np.isfinite(c.sigma) else "∞σ"
    return f"{'≈ ' if c.within else ''}{value} {sigma}"


def _washed(rgba, within: bool):
    """A verdict cell's colour: ``rgba``, or washed towards white (by :data:`_WASH`) when ``within``."""
    if not within:
        return rgba
    return tuple(_WASH + (1 - _WASH) * v for v in rgba[:3]) + (1.0,)


def verdict_grid(matrix, *, vmax=None, linthresh=VERDICT_LINEAR, ax=None, title=None):
    """The ladder's verdict on a study: scenes down, neighbouring rungs' differences across.

    Each cell is coloured by the signed difference upper − lower in % of the lower rung (red
    above, blue below, on a symmetric log scale that is linear within ±``linthresh`` %, so
    that differences of 0.1 % stay visible next to tens of %; beyond ±``vmax`` the colours
    clip), and carries its value and its size in combined error bars; the cells within
    ``matrix.k`` combined error bars are marked ``≈``, washed towards white and hatched, grey
    crossed cells are missing (a rung holds no result; the cell says which). Columns with
    ``parts`` (the density column split into bath | overlap | correlation) are drawn as
    sub-columns; a scene without the split fills the column with its whole difference.

    Each cell patch has the gid ``"cell i j p"`` (scene, column, part) and each mark
    ``"within i j p"``, so that what was drawn can be read back.

    Parameters
    ----------
    matrix : validation.ladder.VerdictMatrix
        ``scenes``, ``columns`` (``quantity``, ``approximation``, ``parts``, ``title``),
        ``cells``, ``k`` and ``breaks`` (rows drawn after a dark line: a new needle).
    vmax : float, optional
        Half-range of the colour scale in % (default :func:`verdict_limit` of the cells).
    linthresh : float
        Half-width in % of the linear part of the colour scale.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw on; a new figure sized to the grid when None.
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import SymLogNorm
    from matplotlib.patches import Rectangle

    cols, rows = matrix.columns, matrix.scenes
    widths = [max(1, len(c.parts)) for c in cols]
    gap = 0.35  # between the quantities
    lefts, x = [], 0.0
    for j, c in enumerate(cols):
        if j and c.quantity != cols[j - 1].quantity:
            x += gap
        lefts.append(x)
        x += widths[j]
    if ax is None:
        _, axes = new_figure(size=(3.2 + 1.2 * x, max(4.4, 2.2 + 0.3 * len(rows))))
        ax = axes[0, 0]
    values = [c.value for line in matrix.cells for cell in line for c in cell]
    vmax = verdict_limit(values) if vmax is None else vmax
    norm = SymLogNorm(linthresh=linthresh, linscale=0.6, vmin=-vmax, vmax=vmax, base=10)
    cmap = plt.get_cmap("RdBu_r")
    for i, line in enumerate(matrix.cells):
        for j, cell in enumerate(line):
            w = widths[j] / len(cell)
            for p, c in enumerate(cell):
                x0 = lefts[j] + p * w
                if c.missing:
                    ax.add_patch(Rectangle((x0, i), w, 1, facecolor=_MISSING, edgecolor="white", hatch="xx",
                                           lw=0.8, gid=f"cell {i} {j} {p}"))
                    ax.text(x0 + w / 2, i + 0.5, c.missing, ha="center", va="center", fontsize=6.5,
                            color="0.3", style="italic")
                    continue
                full = cmap(norm(np.clip(c.value, -vmax, vmax)))
                face = _washed(full, c.within)
                ax.add_patch(Rectangle((x0, i), w, 1, facecolor=face, edgecolor="white", lw=0.8,
                                       gid=f"cell {i} {j} {p}"))
                if c.within:  # washed out, hatched in its own colour: no difference resolved
                    ax.add_patch(Rectangle((x0, i), w, 1, fill=False, hatch="//", edgecolor=full[:3] + (0.45,), lw=0,
                                           gid=f"within {i} {j} {p}"))
                dark = 0.2126 * face[0] + 0.7152 * face[1] + 0.0722 * face[2] < 0.45
                ax.text(x0 + w / 2, i + 0.5, _cell_text(c), ha="center", va="center", fontsize=6.5,
                        color="white" if dark else "black")
    ticks, labels = [], []
    for j, c in enumerate(cols):
        head = c.title.replace(" (", "\n(")
        if c.parts:
            for p, part in enumerate(c.parts):
                ticks.append(lefts[j] + p + 0.5)
                labels.append(f"{head}:\n{part}")
        else:
            ticks.append(lefts[j] + widths[j] / 2)
            labels.append(head)
    for i in matrix.breaks:
        ax.axhline(i, color="0.15", lw=1.6)
    ax.set_xlim(0, x)
    ax.set_ylim(len(rows), 0)
    ax.xaxis.tick_top()
    ax.set_xticks(ticks, labels, fontsize=6.5)
    ax.tick_params(axis="x", length=0)
    ax.set_yticks(np.arange(len(rows)) + 0.5, rows, fontsize=7)
    for q in dict.fromkeys(c.quantity for c in cols):
        js = [j for j, c in enumerate(cols) if c.quantity == q]
        mid = (lefts[js[0]] + lefts[js[-1]] + widths[js[-1]]) / 2
        ax.text(mid, len(rows) + 0.15, {"gamma_T": "gamma_T (translational)", "gamma_R": "gamma_R (rotational)"}.get(q, q),
                ha="center", va="top", fontsize=8.5, weight="bold")
    ax.set_xlabel("upper − lower rung of each pair, for gamma_T (left) and gamma_R (right); cell: the difference in "
                  "% of the lower rung and in combined error bars σ", fontsize=7.5, labelpad=18)
    ax.set_ylabel("scene")
    for side in ax.spines.values():
        side.set_visible(False)
    clipped = any(np.isfinite(v) and abs(v) > vmax for v in values)
    ax.figure.colorbar(ScalarMappable(norm, cmap), ax=ax, fraction=0.04, pad=0.02,
                       extend="both" if clipped else "neither",
                       ticks=[t for t in (-100, -30, -10, -3, -1, -0.3, -0.1, 0, 0.1, 0.3, 1, 3, 10, 30, 100)
                              if abs(t) <= vmax],
                       format="%g", label=f"upper − lower (% of lower rung)\nsymmetric log scale, linear within ±{linthresh:g} %,"
                       f"\nclipped at ±{vmax:g} %"
                       ).ax.tick_params(labelsize=7)
    ax.legend(handles=[Patch(facecolor=_washed(cmap(0.75), True), edgecolor=cmap(0.75), lw=0, hatch="//",
                             label=f"≈, hatched: within k = {matrix.k:g} combined error bars"),
                       Patch(facecolor=cmap(0.75), edgecolor="white", label="solid: differ beyond k"),
                       Patch(facecolor=_MISSING, edgecolor="white", hatch="xx", label="missing: a rung holds no result")],
              fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.07 - 0.6 / max(len(rows), 1)), ncol=3,
              frameon=False)
    if title:
        ax.set_title(title, fontsize=9)
    return ax
