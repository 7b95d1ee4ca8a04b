"""The default collapse speed v_c of the hop regularisation (needlebath._contact.
default_collapse_speed), its use by the MD and the encounter operator, and its bias against
the exact sliding phase. Statistical comparisons use fixed seeds and |a - b| <= tol + k sigma
with k written next to them.
"""

from __future__ import annotations

import math

import pytest

from needlebath import Scene, dsmc, explicit_md
from needlebath._contact import default_collapse_speed


@pytest.mark.parametrize("alpha, mass_ratio, vc", [
    # the stated rule: 0.01 min(1, sqrt(M/m)), times 0.15 when alpha < 0.02
    (0.02, 1.0, 0.01), (0.05, 1.0, 0.01), (0.5, 1.0, 0.01), (1.0, 1.0, 0.01), (0.1, 0.1, 0.01), (0.9, 0.01, 0.01),
    (0.0, 1.0, 0.0015), (0.0199, 1.0, 0.0015), (0.01, 0.1, 0.0015),
    (0.5, 4.0, 0.005), (0.0, 4.0, 0.00075), (0.5, 100.0, 0.001),
])
def test_default_collapse_speed_follows_the_rule(alpha, mass_ratio, vc):
    assert default_collapse_speed(alpha, mass_ratio) == pytest.approx(vc, rel=1e-12)


@pytest.mark.parametrize("alpha, vc", [(0.0, 0.0015), (0.5, 0.01)])
def test_md_and_encounter_record_the_default_they_used(alpha, vc):
    """Without ``collapse_speed`` both the MD and the encounter operator in hops mode take
    the default, and their records carry the value used (the MD's dilute limit is the
    MD's own model)."""
    s = Scene(alpha, density=0.5)
    md = explicit_md.run(s, 2000, replicas=2, seed=1, burn_in_collisions=200, bath=False)
    enc = dsmc.run(s, 2000, replicas=2, seed=1, operator="encounter", collapse="hops", burn_in_collisions=200)
    assert md.to_dict()["parameters"]["collapse_speed"] == pytest.approx(vc, rel=1e-12)
    assert enc.collapse_speed == pytest.approx(vc, rel=1e-12)
    assert enc.to_dict()["parameters"]["collapse_speed"] == pytest.approx(vc, rel=1e-12)


@pytest.mark.slow
def test_slow_default_hops_agree_with_the_exact_slide_at_alpha_0():
    """alpha = 0, M = m, I = 1/12: the encounter operator with hops at the default v_c
    (0.0015) against the exact sliding phase, within 0.1 % + k = 4 combined error bars
    (~0.1 % here; the predicted bias, linear in v_c, is +0.034 % in gamma_T and +0.057 %
    in gamma_R; at v_c = 0.01 it is +0.23 % and +0.38 %, README)."""
    s = Scene(0.0)
    hops = dsmc.run(s, 4_000_000, replicas=8, seed=11, operator="encounter", collapse="hops", workers=2)
    slide = dsmc.run(s, 16_000_000, replicas=8, seed=11, operator="encounter", workers=2)
    assert hops.collapse_speed == pytest.approx(0.0015, rel=1e-12)
    for q in ("gamma_T", "gamma_R"):
        a, b = getattr(hops, q), getattr(slide, q)
        err = math.hypot(a.error, b.error)
        assert abs(a.value - b.value) <= 1e-3 * b.value + 4 * err, (q, a, b)   # k = 4
