"""The density split from real runs, where the answer is known: at alpha = 1 every rung of the
2 x 2 (encounter, fed, overlap-only MD, MD) gives equipartition, so each part of MD − encounter
is zero within its error bar, and the parts add to the total.

Statistical comparisons use fixed seeds and |value| <= k sigma with k written next to them.
"""

from __future__ import annotations

import pytest

from needlebath import Scene, dsmc, explicit_md
from needlebath.dsmc.arrivals import from_record, input_error
from needlebath.validation.ladder import QUANTITIES, split_density


@pytest.fixture(scope="module")
def elastic_split():
    """alpha = 1, M = m, n L^2 = 1: the four rungs at small budgets and their split."""
    scene = Scene(1.0, density=1.0)
    md = explicit_md.run(scene, 60_000, replicas=8, seed=11, workers=2).to_dict()
    ovl = explicit_md.run(scene, 60_000, replicas=8, seed=12, workers=2, returns=False).to_dict()
    enc = dsmc.run(scene, 200_000, replicas=10, seed=13, operator="encounter", workers=2).to_dict()
    arrivals = from_record(md)
    fed = dsmc.run(scene, 200_000, replicas=10, seed=14, operator="encounter", workers=2,
                   arrivals=arrivals).to_dict()
    in_err = {q: input_error(md, arrivals, fed[q]) for q, _ in QUANTITIES}
    return split_density(md, enc, fed, in_err, ovl), fed, arrivals


def test_at_alpha_one_each_part_of_the_split_is_zero(elastic_split):
    split, _, _ = elastic_split
    k = 3.0
    for part in ("total", "bath", "overlap", "correlation", "remainder"):
        for q, _ in QUANTITIES:
            e = split[part][q]
            assert e["err"] > 0 and abs(e["value"]) <= k * e["err"], f"{part} {q}: {e['value']:+.4f} +- {e['err']:.4f}"


def test_the_parts_add_to_the_total(elastic_split):
    split, _, _ = elastic_split
    for q, _ in QUANTITIES:
        parts = split["bath"][q]["value"] + split["overlap"][q]["value"] + split["correlation"][q]["value"]
        assert parts == pytest.approx(split["total"][q]["value"], abs=1e-14)
        assert split["overlap"][q]["value"] + split["correlation"][q]["value"] == pytest.approx(
            split["remainder"][q]["value"], abs=1e-14)


def test_the_fed_rung_measures_the_arrivals_the_md_measured(elastic_split):
    """The fed rung's own measures against the MD's, by the same estimators, within k = 3
    combined error bars."""
    _, fed, arrivals = elastic_split
    k = 3.0
    for name, key in (("fresh_temperature", "arrival_temperature_fresh"),
                      ("returning_temperature", "arrival_temperature_returning"),
                      ("returning_fraction", "returning_fraction")):
        want = getattr(arrivals, name)
        assert abs(fed[key] - want) <= k * fed[f"{key}_err"], f"{key}: {fed[key]} +- {fed[f'{key}_err']} vs {want}"
