"""Long statistical validations of the MD (run with ``pytest -m slow``)."""

import pytest

import explicit_md
from theory.scene import Scene

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("density", [0.1, 1.0])
def test_default_box_is_large_enough(density):
    """Doubling the window (10 L -> 20 L) leaves gamma_T, gamma_R unchanged within error bars."""
    s = Scene(0.5, density=density)
    a = explicit_md.run(s, 800_000, replicas=8, seed=31)
    b = explicit_md.run(s, 800_000, replicas=8, seed=32, box=2 * explicit_md.DEFAULT_BOX)
    assert abs(a.gamma_T.deviation(b.gamma_T)) <= 4  # k = 4
    assert abs(a.gamma_R.deviation(b.gamma_R)) <= 4  # k = 4


def test_collapse_regularisation_vanishes():
    """The regularisation speed v_c of inelastic collapse: gamma_T, gamma_R at v_c = 0.04,
    0.01, 0.0025 agree within error bars (the bias is below the statistical error)."""
    s = Scene(0.5, density=1.0)
    res = {vc: explicit_md.run(s, 600_000, replicas=8, seed=41, collapse_speed=vc)
           for vc in (0.04, 0.01, 0.0025)}
    ref = res[0.0025]
    for vc in (0.04, 0.01):
        assert abs(res[vc].gamma_T.deviation(ref.gamma_T)) <= 4  # k = 4
        assert abs(res[vc].gamma_R.deviation(ref.gamma_R)) <= 4  # k = 4
    # sustained contact is physical, not an artefact of v_c: its time fraction stays finite
    assert res[0.0025].contact_time_fraction.value > 0.005


@pytest.mark.parametrize("mass_ratio, inertia", [(0.003, 1 / 12), (0.01, 1.0)])
def test_heavy_needle_agrees_with_dsmc_long(mass_ratio, inertia):
    """Where recollisions are rare (< 2 %: a very heavy needle, or a slowly turning one)
    the MD agrees with the exact Boltzmann equation (DSMC)."""
    dsmc = pytest.importorskip("dsmc")
    s = Scene(0.5, mass_ratio=mass_ratio, inertia=inertia, density=0.1)
    r = explicit_md.run(s, 1_000_000, replicas=16, seed=7)
    ref = dsmc.run(s, 4_000_000, replicas=16, seed=7)
    assert r.recollision_fraction.value < 0.02
    assert abs(r.gamma_T.deviation(ref.gamma_T)) <= 4  # k = 4
    assert abs(r.gamma_R.deviation(ref.gamma_R)) <= 4  # k = 4
    assert r.gamma_T.error < 0.02 and r.gamma_R.error < 0.02


def test_heavy_needle_leading_face_recollisions():
    """m/M = 0.01, I = 1/12, n L^2 = 0.1 (the case of the issue): gamma_T agrees with the
    DSMC, gamma_R does not. A light point on the leading face of the turning needle is
    struck again and again (5 % of the collisions are recollisions), which the Boltzmann
    equation omits; the deficit grows with the recollision fraction (m/M = 0.003: 1.8 %,
    agrees; 0.01: 5 %, -4 %; 0.03: 12 %, -9 %), so it is physics of the hard needle and
    not an error of the MD. Measured with seed 4: -4.2 standard errors."""
    dsmc = pytest.importorskip("dsmc")
    s = Scene(0.5, mass_ratio=0.01, density=0.1)
    r = explicit_md.run(s, 1_000_000, replicas=16, seed=4)
    ref = dsmc.run(s, 4_000_000, replicas=16, seed=4)
    assert abs(r.gamma_T.deviation(ref.gamma_T)) <= 4  # k = 4
    assert r.gamma_R.deviation(ref.gamma_R) < -2  # k = 2: the MD rotates cooler
    assert 0.03 < r.recollision_fraction.value < 0.08


def test_elastic_equipartition_long():
    for density in (0.1, 1.0):
        r = explicit_md.run(Scene(1.0, density=density), 1_000_000, replicas=8, seed=51)
        assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
        assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
        assert r.diagnostics["anomalies"] == 0
