"""Every chart function takes ax=None, returns the Axes, labels its axes and has a legend."""

from __future__ import annotations

import numpy as np
import pytest

from needlebath.validation import charts


def _check(ax):
    assert ax.get_xlabel() and ax.get_ylabel()
    assert ax.get_legend() is not None and ax.get_legend().get_texts()
    assert charts.png_bytes(ax)[:4] == b"\x89PNG"


def test_charts_return_labelled_axes():
    s = {"x": [0.1, 0.5], "gamma_T": [0.6, 0.8], "gamma_T_err": [0.01, 0.01], "gamma_R": [0.5, 0.7],
         "gamma_R_err": [0.01, 0.01]}
    curve = {"x": np.linspace(0, 1, 5), "gamma_T": np.linspace(0.5, 1, 5), "gamma_R": np.linspace(0.4, 1, 5)}
    _check(charts.temperatures("x", curve, {"dsmc": s}, xlabel="alpha"))
    _check(charts.residuals({"dsmc": {"x": [0.1], "dev_T": [1.0], "dev_R": [-2.0]}}, xlabel="alpha"))
    edges = np.linspace(-3, 3, 7)
    _check(charts.histogram([{"label": "a", "edges": edges, "density": np.full(6, 1 / 6), "error": np.zeros(6),
                              "variance": 1.0}], xlabel="v"))
    _check(charts.density_breakdown([{"label": "a", "theory": 0.7, "dsmc": 0.71, "dsmc_err": 0.01}],
                                    [{"label": "a", "density": [0.1, 1], "value": [0.7, 0.72], "err": [0.01, 0.01]}],
                                    quantity="gamma_T"))
    _check(charts.contact_diagnostics([{"label": "a", "density": [0.1], "recollision_fraction": [0.1],
                                        "contact_time_fraction": [None]}]))
    _check(charts.relaxation({"theory": {"times": [0, 1], "gamma_T": [2, 1], "gamma_R": [0.1, 0.9]}}))
    _check(charts.frozen_rate({"dsmc": {"density": [1], "dev_T": [0.1], "err_T": [0.1], "dev_R": [0], "err_R": [0.1]}}))
    _check(charts.work_precision({"dsmc": {"cpu": [0.1, 1], "abs_error": [0.01, 0.003], "error_bar": [0.01, 0.003]}},
                                 quantity="gamma_T"))
    ax = charts.stability_map([["converges", "stall"], ["biased", "slow"]], [0.1, 1], [0.0, 0.5], xlabel="m/M")
    assert ax.get_xlabel() and ax.get_ylabel()
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(texts) == 4 and any("stall" in t for t in texts)   # the reasons are in the legend


def test_stability_map_rejects_unknown_category():
    with pytest.raises(ValueError):
        charts.stability_map([["nonsense"]], [1], [1], xlabel="x")
