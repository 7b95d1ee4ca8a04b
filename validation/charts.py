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

__all__ = ["temperatures", "residuals", "histogram", "density_breakdown", "contact_diagnostics",
           "relaxation", "frozen_rate", "work_precision", "stability_map", "png_bytes", "new_figure",
           "CATEGORIES"]

STYLE = {
    "theory": dict(color="black"),
    "dsmc": dict(color="tab:blue", marker="o"),
    "dsmc frozen": dict(color="tab:orange", marker="s"),
    "md": dict(color="tab:red", marker="^"),
}

#: Stability-map categories: (code, colour, legend text).
CATEGORIES = (
    ("converges", "#4daf4a", "converges: agrees with its reference within k error bars"),
    ("biased", "#ffd92f", "biased: departs from its reference beyond k error bars"),
    ("slow", "#80b1d3", "slow: error bar above target, or time limit hit"),
    ("stall", "#e41a1c", "fails: stall (event loop stopped advancing)"),
    ("collapse", "#984ea3", "fails: inelastic collapse"),
    ("no root", "#a65628", "fails: no root (the equation has no solution found)"),
    ("error", "#999999", "fails: other error"),
    ("missing", "#ffffff", "not run (method not available)"),
)


def new_figure(nrows=1, ncols=1, *, height_ratios=None, size=(6.4, 4.4)):
    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False,
                             gridspec_kw={"height_ratios": height_ratios} if height_ratios else None)
    return fig, axes


def _ax(ax):
    if ax is None:
        _, axes = new_figure()
        ax = axes[0, 0]
    return ax


def png_bytes(fig_or_ax, dpi=110) -> bytes:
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
    """
    ax = _ax(ax)
    if theory_curve is not None:
        ax.plot(theory_curve["x"], theory_curve["gamma_T"], "-", color="black", lw=1.2, label="theory gamma_T")
        ax.plot(theory_curve["x"], theory_curve["gamma_R"], "--", color="black", lw=1.2, label="theory gamma_R")
    for label, s in series.items():
        st = STYLE.get(label, {"color": None, "marker": "d"})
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

    ``series``: ``label -> {"x", "dev_T", "dev_R"}``.
    """
    ax = _ax(ax)
    ax.axhspan(-k, k, color="0.9", label=f"|dev| <= {k:g} error bars")
    ax.axhline(0, color="black", lw=0.8)
    for label, s in series.items():
        st = STYLE.get(label, {"color": None, "marker": "d"})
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

    ``curves``: list of ``{"label", "edges", "density", "error", "variance"}`` where
    ``variance`` is the theory's variance of the variable in the histogram's units.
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


def density_breakdown(lines, md, *, quantity, ax=None):
    """MD gamma against n L^2 (points) with the density-independent theory and DSMC (lines).

    ``lines``: list of ``{"label", "theory", "dsmc", "dsmc_err"}`` (one per alpha);
    ``md``: list of ``{"label", "density", "value", "err"}``. ``quantity`` is gamma_T or gamma_R.
    """
    ax = _ax(ax)
    for i, (ln, pts) in enumerate(zip(lines, md)):
        color = f"C{i}"
        if ln.get("theory") is not None:
            ax.axhline(ln["theory"], color=color, ls="--", lw=1, label=f"{ln['label']} theory")
        if ln.get("dsmc") is not None:
            ax.axhspan(ln["dsmc"] - ln["dsmc_err"], ln["dsmc"] + ln["dsmc_err"], color=color, alpha=0.25,
                       label=f"{ln['label']} DSMC (+-1 error bar)")
        if pts["density"]:
            ax.errorbar(_arr(pts["density"]), _arr(pts["value"]), yerr=_arr(pts["err"]), marker="^",
                        color=color, ls="-", lw=0.8, capsize=2, label=f"{ln['label']} MD")
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel(f"{quantity} (dimensionless)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax


def contact_diagnostics(md, *, ax=None):
    """MD recollision fraction and contact-time fraction against n L^2.

    ``md``: list of ``{"label", "density", "recollision_fraction", "contact_time_fraction"}``.
    """
    ax = _ax(ax)
    drawn = False
    for i, pts in enumerate(md):
        for key, ls, name in (("recollision_fraction", "-", "recollisions / collisions"),
                              ("contact_time_fraction", ":", "time in sustained contact / time")):
            vals = _arr(pts.get(key, []))
            if len(vals) and np.isfinite(vals).any():
                ax.plot(_arr(pts["density"]), vals, ls=ls, marker="^", color=f"C{i}", label=f"{pts['label']} {name}")
                drawn = True
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel("fraction (dimensionless)")
    if not drawn:
        ax.text(0.5, 0.5, "no MD diagnostics available", ha="center", va="center", transform=ax.transAxes)
        ax.plot([], [], " ", label="(no data)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax


def relaxation(curves, *, ax=None):
    """gamma_T(t) (solid) and gamma_R(t) (dashed) per method, with error bars where stochastic.

    ``curves``: ``label -> {"times", "gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"}``.
    """
    ax = _ax(ax)
    seen = {}
    for label, c in curves.items():
        method = label.split()[0]
        st = dict(STYLE.get(method, {"color": None}))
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

    ``series``: ``label -> {"density", "dev_T", "err_T", "dev_R", "err_R"}`` in percent.
    """
    ax = _ax(ax)
    ax.axhline(0, color="black", lw=0.8, label="theory")
    for label, s in series.items():
        st = STYLE.get(label, {"color": None, "marker": "d"})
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


def work_precision(series, *, quantity, ax=None):
    """|error| of gamma against CPU seconds (log-log), with the 1/sqrt(cost) slope.

    ``series``: ``label -> {"cpu", "abs_error", "error_bar"}``; markers are the measured
    |x - reference|, the thin line through open markers the run's own error bar.
    """
    ax = _ax(ax)
    longest = None
    for label, s in series.items():
        st = STYLE.get(label, {"color": None, "marker": "d"})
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
    ax.set_ylabel(f"|{quantity} - reference| (dimensionless)")
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.grid(alpha=0.3, which="both")
    return ax


def stability_map(categories, xvalues, yvalues, *, xlabel, ylabel="restitution alpha", ax=None, notes=None):
    """Coloured grid of categories, shape (len(yvalues), len(xvalues)), legend with reasons."""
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
