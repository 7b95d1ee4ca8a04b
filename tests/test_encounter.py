"""The encounter operator (rung 3, the exact dilute limit; needlebath.dsmc.encounter).

Statistical comparisons use fixed seeds and |a - b| <= k sigma with k written next to
them; sigma combines the error bars of both sides in quadrature.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from needlebath import InputError, Scene, dsmc
from needlebath.dsmc import encounter as E
from needlebath.dsmc import kernel as K
from needlebath.dsmc.solver import EncounterResult

K_SIGMA = 4.0


def _check_within(value, target, error, k=K_SIGMA, what=""):
    assert math.isfinite(error) and error > 0, f"{what}: no error bar ({error})"
    assert abs(value - target) <= k * error, (
        f"{what}: {value:.6f} vs {target:.6f}, {abs(value - target) / error:.1f} sigma (k = {k})")


# --- equipartition at alpha = 1 (catches both traps of PHYSICS.md) ----------------------

@pytest.mark.parametrize("scene, collisions", [
    (Scene(1.0), 4 * 10**6),
    (Scene(1.0, mass_ratio=5.0, inertia=1 / 16, density=0.1), 4 * 10**6),
])
def test_equipartition_at_alpha_1(scene, collisions):
    """gamma_T = gamma_R = 1 to a few 0.1 %: trap 2 (the finite-n rotation kept between
    instantaneous encounters) gives gamma_T ~1.5 % high at n L^2 = 1 and trap 1 (starting
    from the contact operator's sampled contact) gamma_R ~0.68."""
    r = dsmc.run(scene, collisions, replicas=16, seed=11, operator="encounter", workers=2)
    assert isinstance(r, EncounterResult) and r.operator == "encounter"
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert est.error < 2e-3, f"{q}: error bar {est.error} too large for a 0.3 % test"
        _check_within(est.value, 1.0, est.error, what=q)   # k = 4
    assert r.capped_encounters == 0 and r.diagnostics["anomalies"] == 0
    assert r.hops_per_collision.value == 0.0  # no regularisation at alpha = 1


@pytest.mark.slow
def test_equipartition_at_alpha_1_to_a_tenth_of_a_percent():
    r = dsmc.run(Scene(1.0), 10**8, replicas=32, seed=12, operator="encounter", workers=2)
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert est.error < 2.5e-4
        _check_within(est.value, 1.0, est.error, what=q)   # k = 4: |gamma - 1| < 0.1 %
        assert abs(est.value - 1.0) < 1e-3
