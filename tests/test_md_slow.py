"""Long statistical validations of the MD (run with ``pytest -m slow``)."""

import math

import numpy as np
import pytest

from needlebath import dsmc, explicit_md
from needlebath.scene import Scene

from helpers import rebin

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("density", [0.1, 1.0])
def test_default_box_is_large_enough(density):
    """Doubling the window (20 L -> 40 L) leaves gamma_T, gamma_R and the recollision
    fraction unchanged within error bars (a 10 L window is not: its walls thermalise
    scattered points the needle would catch up with, 47.50(4) % recollisions against
    47.74(5) % at alpha = 0.5, n L^2 = 1)."""
    s = Scene(0.5, density=density)
    a = explicit_md.run(s, 800_000, replicas=8, seed=31)
    b = explicit_md.run(s, 800_000, replicas=8, seed=32, box=2 * explicit_md.DEFAULT_BOX)
    assert abs(a.gamma_T.deviation(b.gamma_T)) <= 4  # k = 4
    assert abs(a.gamma_R.deviation(b.gamma_R)) <= 4  # k = 4
    assert abs(a.recollision_fraction.deviation(b.recollision_fraction)) <= 4  # k = 4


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


def test_heavy_slowly_turning_needle_agrees_with_dsmc_long():
    """m/M = 0.01 with I = M L^2 (a needle that turns slowly): recollisions are rare
    (0.44 %) and the MD agrees with the exact Boltzmann equation (DSMC). Measured with 4e6
    collisions, 16 replicas, seed 4, 20 L window: gamma_T -0.0, gamma_R -0.2 standard
    errors."""
    s = Scene(0.5, mass_ratio=0.01, inertia=1.0, density=0.1)
    r = explicit_md.run(s, 4_000_000, replicas=16, seed=4)
    ref = dsmc.run(s, 16_000_000, replicas=16, seed=4)
    assert r.recollision_fraction.value < 0.01
    assert abs(r.gamma_T.deviation(ref.gamma_T)) <= 4  # k = 4
    assert abs(r.gamma_R.deviation(ref.gamma_R)) <= 4  # k = 4
    assert r.gamma_T.error < 0.01 and r.gamma_R.error < 0.02


@pytest.mark.parametrize("mass_ratio, recollisions", [(0.003, (0.012, 0.025)), (0.01, (0.03, 0.08))])
def test_heavy_needle_leading_face_recollisions(mass_ratio, recollisions):
    """m/M = 0.01 and 0.003, I = M L^2 / 12, n L^2 = 0.1 (a heavy needle): gamma_T
    agrees with the DSMC, gamma_R is low by about the recollision fraction. A light point
    on the leading face of the turning needle is struck again (5.1 % of the collisions at
    m/M = 0.01, 1.8 % at 0.003), which the Boltzmann equation omits; with I = M L^2 the
    recollisions fall to 0.44 % and the MD agrees (test above), so the deficit is physics of
    the hard needle, not an error of the MD. Measured with 4e6 collisions, 16 replicas,
    seed 4, 20 L window: gamma_R -5.0 % (-14.6 standard errors) at m/M = 0.01, -3.1 %
    (-3.8) at 0.003; gamma_T -2.3 and +0.2 standard errors."""
    s = Scene(0.5, mass_ratio=mass_ratio, density=0.1)
    r = explicit_md.run(s, 4_000_000, replicas=16, seed=4)
    ref = dsmc.run(s, 16_000_000, replicas=16, seed=4)
    f = r.recollision_fraction.value
    assert recollisions[0] < f < recollisions[1]
    assert abs(r.gamma_T.deviation(ref.gamma_T)) <= 4  # k = 4
    assert r.gamma_R.deviation(ref.gamma_R) < -2  # k = 2: the MD rotates cooler
    deficit = 1 - r.gamma_R.value / ref.gamma_R.value
    assert deficit < 2.5 * f  # of the order of the recollision fraction


def test_elastic_equipartition_long():
    for density in (0.1, 1.0):
        r = explicit_md.run(Scene(1.0, density=density), 1_000_000, replicas=8, seed=51)
        assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
        assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
        assert r.diagnostics["anomalies"] == 0


# ---- implicit far bath against the explicit window (same scene, seed, statistics) ------
def _combined(a, b):
    return abs(a.value - b.value) / math.hypot(a.error, b.error)


@pytest.mark.parametrize("alpha, density", [(0.5, 1.0), (0.9, 1.0), (0.5, 0.1), (0.9, 0.1)])
def test_implicit_far_bath_agrees_with_explicit_window(alpha, density):
    """M = m, I = 1/12, 2e6 collisions, 8 replicas, seed 1 in each mode.

    gamma_T, gamma_R (box 10 in both modes) agree within k = 4 combined error bars
    (explicit reference at alpha = 0.5, n = 1: gamma_T = 0.5537 +- 0.0009, gamma_R =
    0.4203 +- 0.0008). The recollision fraction and the bath density near the needle are
    compared with the explicit mode in a 20 L window: the explicit 10 L window holds a
    fixed number of points (100 at n = 1), and the cooled points that gather around the
    needle deplete the rest of the window, so its density near the needle is ~2.5 % lower
    (~1 % in 20 L, hence the density is compared relative to its value at r ~ 2 L) and
    its recollision fraction 0.3 % lower (47.40 +- 0.04 % against 47.70 +- 0.04 %
    implicit, 47.61 +- 0.03 % explicit in 20 L, 47.69 +- 0.05 % implicit in 20 L, at
    alpha = 0.5, n = 1); the implicit bath is grand-canonical. The bath temperature near
    the needle is compared with the 20 L window too (the 10 L walls, 2.5 L from the
    needle at worst, warm the explicit bath at r ~ 1-2.5 L by up to ~1 %).
    """
    s = Scene(alpha, mass_ratio=1.0, inertia=1 / 12, density=density)
    imp = explicit_md.run(s, 2_000_000, replicas=8, seed=1, far_bath="implicit", box=10.0)
    exp = explicit_md.run(s, 2_000_000, replicas=8, seed=1, far_bath="explicit", box=10.0)
    assert imp.far_bath == "implicit" and exp.far_bath == "explicit"
    assert _combined(imp.gamma_T, exp.gamma_T) <= 4  # k = 4
    assert _combined(imp.gamma_R, exp.gamma_R) <= 4  # k = 4
    big = explicit_md.run(s, 2_000_000, replicas=8, seed=2, far_bath="explicit", box=20.0)
    assert _combined(imp.recollision_fraction, big.recollision_fraction) <= 4  # k = 4
    # bath profile in annuli of 0.25 L out to 2 L: temperature, and density relative to its
    # value at 1.75 < r < 2 L (the absolute level of the fixed-N explicit window is still
    # ~1 % low at 20 L: see above)
    edges = np.arange(0.0, 2.01, 0.25)
    di, ei, ti, eti = rebin(imp.bath, edges)
    de, ee, te, ete = rebin(big.bath, edges)
    assert np.all(np.abs(ti[1:] - te[1:]) <= 4 * np.hypot(eti[1:], ete[1:]))  # k = 4
    qi, qe = di[1:-1] / di[-1], de[1:-1] / de[-1]
    eqi = qi * np.hypot(ei[1:-1] / di[1:-1], ei[-1] / di[-1])
    eqe = qe * np.hypot(ee[1:-1] / de[1:-1], ee[-1] / de[-1])
    assert np.all(np.abs(qi - qe) <= 4 * np.hypot(eqi, eqe))  # k = 4


def test_implicit_elastic_equipartition_and_equilibrium_edge_long():
    """alpha = 1, implicit: gamma_T = gamma_R = 1 within k = 4, and the bath in the outer
    annuli of the profile (r > 1.5 L, where it is mostly the Monte Carlo integral of the
    untracked present lines) has density n and temperature T within k = 4. 32 replicas: a
    bin's error bar comes from the spread of the replicas, and with 8 (7 degrees of freedom)
    one of the 16 values beyond k = 4 has a chance of 8 % (measured with the needle-disk
    bath's stream: one bin at +4.9 with an error bar 2.5 x smaller than its neighbours');
    with 32 it is 0.6 % (measured at seeds 1 and 2: max |z| 1.9)."""
    r = explicit_md.run(Scene(1.0, mass_ratio=1.0, inertia=1 / 12, density=1.0), 2_000_000,
                        replicas=32, seed=1, far_bath="implicit")
    assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
    assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
    b = r.bath
    edge = b.radii > 1.5
    assert np.all(np.abs(b.density[edge] - 1) <= 4 * b.density_err[edge])  # k = 4
    assert np.all(np.abs(b.temperature[edge] - 1) <= 4 * b.temperature_err[edge])  # k = 4


def test_dilute_implicit_bath_agrees_with_explicit_window():
    """n L^2 = 0.03, where every tracked point of the implicit bath is active (no wake-ups):
    gamma_T, gamma_R and the recollision fraction agree with the explicit window of the
    same side (20 L, 12 points) within k = 4 combined error bars. Measured (the bath of
    the previous build): gamma_T 0.5536(12) against 0.5536(8), gamma_R 0.4445(8) against
    0.4410(11), recollisions 40.99(5) % against 41.11(5) %."""
    s = Scene(0.5, density=0.03)
    imp = explicit_md.run(s, 1_000_000, replicas=8, seed=3, far_bath="implicit")
    exp = explicit_md.run(s, 1_000_000, replicas=8, seed=4, far_bath="explicit")
    assert imp.diagnostics["wakeups_per_collision"] == 0
    assert _combined(imp.gamma_T, exp.gamma_T) <= 4  # k = 4
    assert _combined(imp.gamma_R, exp.gamma_R) <= 4  # k = 4
    assert _combined(imp.recollision_fraction, exp.recollision_fraction) <= 4  # k = 4
