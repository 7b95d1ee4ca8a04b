"""The registry of studies: every study module found, in report order, with fixed points
(keys, hence seeds).

The digests are sha256 of the sorted point keys ("\\n"-joined) of the points without a
``collapse_speed`` option (the encounter map's small-v_c points are ordinary dsmc points with
that option); a change of a digest changes the seeds of a budget's points.
"""

from __future__ import annotations

import hashlib

import pytest

from needlebath.explicit_md import DEFAULT_COLLAPSE_SPEED
from needlebath.validation import budget
from needlebath.validation.points import point_key, rung
from needlebath.validation.regress import regress_points
from needlebath.validation.studies import all_studies, registry

REPORT_ORDER = ["fig2", "fig3", "fig4", "fig56", "density", "relax", "frozen", "work_precision",
                "work_precision_dilute", "validity_mass_ratio", "validity_inertia", "map_theory_mass_ratio",
                "map_theory_density", "map_dsmc_mass_ratio", "map_dsmc_density", "map_md_mass_ratio",
                "map_md_density", "map_encounter_mass_ratio", "atlas_check"]
DIGESTS = {"quick": (300, "982127408061dd5cebc41018731a0985877ee16a695069b3c8fe18e095f8aa80"),
           # full: its four simulated relaxation points changed on purpose (1e5 replicas, not 2e5: the limit of one call)
           "full": (958, "1dc24a5dc0666efb89d0ff0266af8ec97e2c6f453ba3376be7daf718cbf9baec")}
REGRESS_DIGEST = (28, "a2f4ed8a2a537ad962c114fbf5a1810a411acc2c6bd5bcc10afa207004d38d39")


def _digest(keys):
    keys = sorted(set(keys))
    return len(keys), hashlib.sha256("\n".join(keys).encode()).hexdigest()


def test_every_module_is_a_study_and_the_report_order_holds():
    for module in registry():
        for name in ("ORDER", "SUMMARY", "studies", "analyse", "render"):
            assert hasattr(module, name), (module.__name__, name)
    assert [st.name for _, st in all_studies(budget.QUICK)] == REPORT_ORDER


@pytest.mark.parametrize("name", ["quick", "full"])
def test_point_keys_are_those_of_the_previous_layout(name):
    pts = [p for _, st in all_studies(budget.budget(name)) for p in st.points]
    old = [p for p in pts if rung(p) != "overlap"]
    assert _digest(point_key(p) for p in old if "collapse_speed" not in p.opts) == DIGESTS[name]
    # the density study's overlap-only MD stands beside each of its MD points, and only there
    density = [p for _, st in all_studies(budget.budget(name)) if st.name == "density" for p in st.points]
    overlap = [p for p in pts if rung(p) == "overlap"]
    assert sorted(point_key(p) for p in overlap) == sorted(
        point_key(type(p).make("md", p.scene, task=p.task, **dict(p.opts, returns=False)))
        for p in density if rung(p) == "md")
    small = [p for p in pts if "collapse_speed" in p.opts]
    assert small and all(p.method == "dsmc" and rung(p) == "encounter" for p in small)
    assert {p.opts["collapse_speed"] for p in small} == {DEFAULT_COLLAPSE_SPEED / 4}


def test_regress_points_are_those_of_the_stored_baseline():
    assert _digest(point_key(p) for p in regress_points()) == REGRESS_DIGEST


@pytest.mark.parametrize("name", ["quick", "full"])
def test_every_point_of_a_budget_is_within_the_methods_limits(name):
    # a point beyond a method's input limits fails only when it is reached, hours into --full
    # (the full budget's relaxation once asked for 2e5 replicas, over limits.MAX_REPLICAS)
    from needlebath.dsmc.solver import MAX_RUN_REPLICAS
    from needlebath.limits import MAX_COLLISIONS, MAX_REPLICAS, MAX_TIMES
    for _, st in all_studies(budget.budget(name)):
        for p in st.points:
            o, where = p.opts, f"{st.name}: {p.method} {p.task} {p.scene}"
            assert 1 <= o.get("replicas", 1) <= MAX_REPLICAS, where
            if p.method == "dsmc" and p.task == "steady":
                assert o.get("replicas", 1) <= MAX_RUN_REPLICAS, where
            assert 1 <= o.get("collisions", 1) <= MAX_COLLISIONS, where
            assert len(o.get("times", ())) <= MAX_TIMES, where
