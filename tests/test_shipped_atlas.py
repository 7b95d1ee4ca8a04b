"""The atlas the package ships (``validation/atlas.json``): its provenance, its nodes, its stated
error bars, and its coverage of held-out runs.

The fast tests read the shipped file and hold it to what issue 21 asks of it (its node values at
the nodes, its provenance, at least 30 held-out scenes). The slow test reruns the cheapest
held-out scenes with an encounter DSMC of its own seed and holds predict's dilute answers to
them in units of the combined error bar.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from needlebath import Scene, dsmc
from needlebath.validation import atlas as A
from needlebath.validation import predict as P

ATLAS = P.default_atlas()
pytestmark = pytest.mark.skipif(ATLAS is None, reason="the package ships no atlas")


def test_the_shipped_atlas_has_its_provenance_and_its_held_out_scenes():
    prov = ATLAS.provenance
    for key in ("version", "seed", "command", "cpu_seconds", "collapse_model", "held_out_seed"):
        assert prov.get(key) not in (None, ""), key
    assert prov["collapse_model"] == "slide" and "needlebath atlas" in prov["command"]
    assert ATLAS.held_out["summary"]["count"] >= 30
    assert [tuple(r["scene"][k] for k in ("alpha", "mass_ratio", "inertia")) for r in ATLAS.held_out["scenes"]] \
        == [(s.restitution, s.mass_ratio, s.inertia) for s in A.HELD_OUT][:len(ATLAS.held_out["scenes"])]
    for q in ("gamma_T", "gamma_R"):
        assert math.isfinite(ATLAS.held_out["summary"][q]["excess_relative"])
    # the refinement over the light needles ships with it, on the grid the build computes
    r = ATLAS.refinement
    assert r is not None and np.allclose(10 ** r.log10_mass_ratio, A.REFINED_MASS_RATIOS, rtol=1e-14, atol=0)
    assert np.allclose(10 ** r.log10_inertia, A.REFINED_INERTIAS, rtol=1e-14, atol=0)


def test_predict_reads_the_shipped_nodes_at_the_nodes():
    j, k, m = 7, 4, 1  # alpha 0.5, M = m, the second inertia
    scene = Scene(A.ALPHAS[j], mass_ratio=A.MASS_RATIOS[k], inertia=A.INERTIAS[m])
    pr = P.predict(scene, 0.5, dilute=True, max_cpu=0)
    assert pr.source == "atlas"
    assert pr.gamma_T.value == ATLAS.gamma_T[j, k, m] and pr.gamma_R.value == ATLAS.gamma_R[j, k, m]
    # the node error is part of the stated error bar, and so is the interpolation error
    assert pr.error_budget["statistical"]["gamma_T"] == pytest.approx(ATLAS.gamma_T_err[j, k, m], rel=1e-12)
    assert pr.gamma_T.error > ATLAS.gamma_T_err[j, k, m]


def _cheapest_held_out(count):
    rows = sorted(ATLAS.held_out["scenes"], key=lambda r: r["collisions"])
    return rows[:count]


@pytest.mark.slow
def test_the_atlas_covers_fresh_runs_at_held_out_scenes():
    """Four held-out scenes rerun at their nearest node's collisions (a quarter of the held-out
    run), seed 31: predict's dilute answer within 3 combined error bars of each, and within 2 for
    at least 7 of the 8 values (k = 2 covers 95 % of a normal error)."""
    zs = []
    for row in _cheapest_held_out(4):
        s = row["scene"]
        scene = Scene(s["alpha"], mass_ratio=s["mass_ratio"], inertia=s["inertia"])
        pr = P.predict(scene, 0.5, dilute=True, max_cpu=0)
        run = dsmc.run(scene, row["collisions"] // A.HELD_OUT_FACTOR, seed=31, operator="encounter",
                       replicas=A.REPLICAS)
        for q in ("gamma_T", "gamma_R"):
            est, got = getattr(pr, q), getattr(run, q)
            zs.append((est.value - got.value) / math.hypot(est.error, got.error))
    z = np.abs(zs)
    assert np.all(z <= 3) and np.sum(z <= 2) >= 7, zs
