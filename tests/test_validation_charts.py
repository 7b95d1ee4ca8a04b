"""Every chart function takes ax=None, returns the Axes, labels its axes and has a legend."""

from __future__ import annotations

import numpy as np
import pytest

from needlebath.validation import charts


def _check(ax, drawn=(), labels=()):
    """Labelled axes, a legend naming ``labels``, every value of ``drawn`` among the y data of
    the Axes' lines and markers, and a PNG."""
    assert ax.get_xlabel() and ax.get_ylabel()
    assert ax.get_legend() is not None and ax.get_legend().get_texts()
    legend = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert all(label in legend for label in labels), (labels, legend)
    ys = np.concatenate([np.ravel(line.get_ydata()).astype(float) for line in ax.get_lines()]
                        + [np.ravel(c.get_offsets()[:, 1]) for c in ax.collections if len(c.get_offsets())]
                        + [np.empty(0)])
    missing = [y for y in drawn if not np.any(np.isclose(ys, y))]
    assert not missing, f"values not drawn: {missing}"
    assert charts.png_bytes(ax)[:4] == b"\x89PNG"


def test_charts_return_labelled_axes():
    s = {"x": [0.1, 0.5], "gamma_T": [0.61, 0.83], "gamma_T_err": [0.01, 0.01], "gamma_R": [0.52, 0.73],
         "gamma_R_err": [0.01, 0.01]}
    curve = {"x": np.linspace(0, 1, 5), "gamma_T": np.linspace(0.5, 1, 5), "gamma_R": np.linspace(0.4, 1, 5)}
    _check(charts.temperatures("x", curve, {"dsmc": s}, xlabel="alpha"), drawn=(0.61, 0.83, 0.52, 0.73), labels=("dsmc",))
    _check(charts.residuals({"dsmc": {"x": [0.1], "dev_T": [1.0], "dev_R": [-2.0]}}, xlabel="alpha"), drawn=(1.0, -2.0),
           labels=("dsmc",))
    edges = np.linspace(-3, 3, 7)
    _check(charts.histogram([{"label": "a", "edges": edges, "density": np.full(6, 1 / 6), "error": np.zeros(6),
                              "variance": 1.0}], xlabel="v"))
    _check(charts.density_breakdown({"density": [0.1, 1], "value": [0.7, 0.72], "err": [0.01, 0.01]},
                                    quantity="gamma_T", encounter=(0.69, 0.002), contact=(0.71, 0.001), theory=0.7,
                                    overlap_density=0.5, fit={"intercept": 0.69, "slope": 0.03, "slope_err": 0.01,
                                                              "n_max": 0.3}))
    _check(charts.contact_diagnostics([{"label": "a", "density": [0.1], "recollision_fraction": [0.1],
                                        "contact_time_fraction": [None], "limit_recollision_fraction": 0.09}]))
    _check(charts.ladder_residuals({"recollisions: encounter DSMC − contact DSMC": {"x": [0.1, 0.5], "rel": [-3, -1],
                                                                                   "rel_err": [0.2, 0.2]}},
                                   quantity="gamma_R", xlabel="alpha"))
    _check(charts.relaxation({"theory": {"times": [0, 1], "gamma_T": [2, 1], "gamma_R": [0.1, 0.9]}}),
           drawn=(2, 1, 0.1, 0.9), labels=("theory",))
    _check(charts.frozen_rate({"dsmc": {"density": [1], "dev_T": [0.1], "err_T": [0.1], "dev_R": [0], "err_R": [0.1]}}))
    _check(charts.work_precision({"dsmc": {"cpu": [0.1, 1], "abs_error": [0.01, 0.003], "error_bar": [0.01, 0.003]}},
                                 quantity="gamma_T"), drawn=(0.01, 0.003), labels=("dsmc",))
    ax = charts.stability_map([["converges", "stall"], ["biased", "slow"]], [0.1, 1], [0.0, 0.5], xlabel="m/M")
    assert ax.get_xlabel() and ax.get_ylabel()
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(texts) == 4 and any("stall" in t for t in texts)   # the reasons are in the legend


def test_value_map_colours_marks_and_annotates():
    ax = charts.value_map([[0.5, 3.0], [np.nan, 12.0]], [0.1, 1], [0.0, 0.5], xlabel="m/M", cbar_label="|d| (%)",
                          notes=[["a", "b"], ["", "d"]], mark=[[True, False], [False, False]], mark_label="within 1 %")
    assert ax.get_xlabel() and ax.get_ylabel()
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "within 1 %" in texts
    assert sum(1 for p in ax.patches if p.get_linewidth() > 2) == 1   # one outlined cell
    assert {t.get_text() for t in ax.texts} == {"a", "b", "d"}
    assert charts.png_bytes(ax)[:4] == b"\x89PNG"


def test_stability_map_rejects_unknown_category():
    with pytest.raises(ValueError):
        charts.stability_map([["nonsense"]], [1], [1], xlabel="x")
