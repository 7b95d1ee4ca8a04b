"""The overlap-only MD (``explicit_md.run(..., returns=False)``): the needle-disk bath with
every point forgotten when it leaves the needle's disk and no fresh entry checked against
the needle's past. Every arrival is a fresh equilibrium one, as in the encounter limit,
while encounters may overlap: equipartition at alpha = 1, the encounter limit as n -> 0
(against the encounter DSMC, an independent implementation), no returning arrivals and
fresh arrivals at the bath temperature, its inputs and its record."""

import pytest

from needlebath import dsmc, explicit_md
from needlebath.scene import InputError, Scene


def _overlap_only(scene, collisions, seed, **kw):
    return explicit_md.run(scene, collisions, replicas=8, seed=seed, bath=False, returns=False, **kw)


def test_equipartition_at_alpha_1():
    """alpha = 1, n L^2 = 1 (most encounters overlap): gamma_T = gamma_R = 1 within k = 4
    error bars (1e6 collisions, 8 replicas: errors ~0.002)."""
    r = _overlap_only(Scene(1.0, density=1.0), 1_000_000, seed=41)
    assert abs(r.gamma_T.value - 1.0) <= 4 * r.gamma_T.error  # k = 4
    assert abs(r.gamma_R.value - 1.0) <= 4 * r.gamma_R.error  # k = 4
    assert r.diagnostics["anomalies"] == 0


def test_every_arrival_is_fresh_and_at_the_bath_temperature():
    """alpha = 0.5, n L^2 = 1: no entry is a returning one (returning_fraction exactly 0, no
    entry rejected, no check made), the fresh entries' mean kinetic energy is the
    equilibrium flux's within k = 4 error bars (the MD with returns gives 1.0151(16) there:
    its fresh lines are filtered by the needle's past), and encounters do overlap (the
    overlap fraction is 0.85 in the MD; here more than half)."""
    r = _overlap_only(Scene(0.5, density=1.0), 1_000_000, seed=42)
    assert r.returning_fraction.value == 0.0
    assert r.diagnostics["fresh_entries_rejected_fraction"] == 0.0
    assert r.diagnostics["flights_examined_per_fresh_entry"] == 0.0
    assert r.diagnostics["lookback_overflows"] == 0
    T = r.arrival_temperature_fresh
    assert abs(T.value - 1.0) <= 4 * T.error  # k = 4
    assert T.error < 0.004  # fine enough to see the MD's +0.015
    assert r.overlap_fraction.value > 0.5
    assert r.diagnostics["anomalies"] == 0


def _encounter_limit_agrees(scene, md_collisions, dsmc_collisions, seed, k):
    md = _overlap_only(scene, md_collisions, seed)
    # the MD's own contact model in the limit: hops at the same default v_c
    ref = dsmc.run(scene, dsmc_collisions, operator="encounter", collapse="hops", replicas=8, seed=seed + 1)
    assert md.collapse_speed == dict(ref.provenance.parameters)["collapse_speed"]
    for q in ("gamma_T", "gamma_R"):
        a, b = getattr(md, q), getattr(ref, q)
        assert abs(a.deviation(b)) <= k, (q, a, b)  # k combined error bars


def test_dilute_limit_is_the_encounter_operator():
    """alpha = 0.5, n L^2 = 0.01 (2 % of encounters overlap): the overlap-only MD's gamma_T,
    gamma_R against the encounter DSMC's within k = 4 combined error bars (MD 1e6
    collisions, DSMC 2e5; errors ~0.0015 and ~0.004)."""
    _encounter_limit_agrees(Scene(0.5, density=0.01), 1_000_000, 200_000, seed=43, k=4)


@pytest.mark.slow
@pytest.mark.parametrize("alpha, mass_ratio", [(0.5, 1.0), (0.2, 1.0), (0.5, 10.0)])
def test_dilute_limit_is_the_encounter_operator_long(alpha, mass_ratio):
    """As above at n L^2 = 0.003, errors ~0.001 (MD 8e6 collisions, DSMC 2e6), k = 4, also
    at small alpha and for a light needle."""
    _encounter_limit_agrees(Scene(alpha, mass_ratio=mass_ratio, density=0.003), 8_000_000, 2_000_000,
                            seed=44, k=4)


def test_inputs_and_record():
    """returns=False needs the implicit far bath (one-line InputError otherwise), returns
    must be a bool; the result, its record and its provenance carry it."""
    s = Scene(0.5, density=0.3)
    with pytest.raises(InputError, match="far_bath='implicit'"):
        explicit_md.run(s, 100, far_bath="explicit", returns=False)
    with pytest.raises(InputError, match="far_bath='implicit'"):
        explicit_md.relax(s, 1.0, 1.0, [0.0, 1.0], walls="specular", returns=False)
    with pytest.raises(InputError, match="returns must be True or False"):
        explicit_md.run(s, 100, returns="no")
    r = explicit_md.run(s, 2000, replicas=2, seed=1, bath=False, returns=False)
    d = r.to_dict()
    assert r.returns is False and d["returns"] is False and d["parameters"]["returns"] is False
    rel = explicit_md.relax(s, 1.0, 1.0, [0.0, 0.5], replicas=2, seed=1, returns=False)
    assert dict(rel.provenance.parameters)["returns"] is False
    assert explicit_md.run(s, 2000, replicas=2, seed=1, bath=False).to_dict()["returns"] is True
