"""Physics of the DSMC: exact limits, density (in)dependence, the frozen-rate bias, and the
measured deviations from the Gaussian-ansatz theory.

Every comparison is |x - reference| <= k * error with k written next to it. Fixed seeds.
"""

import math

import pytest

from needlebath import dsmc
from needlebath import theory
from needlebath.scene import Scene


def _close(est, ref, k, ref_err=0.0):
    return abs(est.value - ref) <= k * math.hypot(est.error, ref_err)


def test_elastic_needle_is_at_bath_temperature():
    # alpha = 1: equipartition with the bath, gamma_T = gamma_R = 1 for any m/M, I
    r = dsmc.run(Scene(1.0, mass_ratio=2.0, inertia=1 / 16), 4_000_000, replicas=8, seed=2, workers=2)
    assert _close(r.gamma_T, 1.0, 4)  # k = 4
    assert _close(r.gamma_R, 1.0, 4)  # k = 4
    assert r.gamma_T.error < 2e-3  # the test has teeth


def test_light_bath_gives_half_one_plus_alpha():
    """m/M -> 0: gamma_T = gamma_R = (1 + alpha)/2 (paper eq 18), where the Gaussian
    ansatz becomes exact. At m/M = 1e-3 the correlation time (~ M/m collisions) leaves
    error bars of ~0.9 % with 1e7 collisions (k = 4: 3.5-4 %); at m/M = 1e-2 they are
    0.27 % (k = 4: 1.1 %), and the O(m/M) correction (-0.6 %, -0.8 %) is resolved, so
    the DSMC is held to the theory there (whose limit is eq 18: test_theory_solve), and
    to the limit itself within the theory's correction (measured -0.15 and +0.02 %
    from the theory)."""
    alpha = 0.4
    scene = Scene(alpha, mass_ratio=1e-2)
    r = dsmc.run(scene, 10_000_000, replicas=8, seed=3, workers=2)
    th = theory.solve(scene)
    assert _close(r.gamma_T, th.gamma_T, 4)  # k = 4
    assert _close(r.gamma_R, th.gamma_R, 4)  # k = 4
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert est.error < 0.003 * est.value  # the test has teeth
        assert abs(est.value - (1 + alpha) / 2) <= abs(getattr(th, q) - (1 + alpha) / 2) + 4 * est.error  # k = 4
    # correlation time ~ M/m collisions: the error bar must show it
    assert r.autocorrelation_time["gamma_T"].collisions > 10


def test_non_rotating_needle_is_a_disk_tracer():
    # I -> inf (k -> 0): the normal velocity is that of a 1D tracer, Gaussian at
    # gamma = (1 + alpha) M / (2M + (1 - alpha) m) (Martin & Piasecki 1999). With I = 1e6
    # the needle hardly turns (the axial velocity keeps its initial value for ~1000 time
    # units), so the normal component is measured from the grid-time histogram.
    alpha, m = 0.3, 2.0
    expect = (1 + alpha) / (2 + (1 - alpha) * m)
    r = dsmc.run(Scene(alpha, mass_ratio=m, inertia=1e6), 2_000_000, replicas=8, seed=4, workers=2,
                 histograms=True, burn_in_time=30.0)
    var = r.histograms["v_normal"].variance
    assert _close(var, expect, 4)  # k = 4   (M = T = 1: variance = gamma)
    assert var.error < 0.01 * expect
    # and it is Gaussian there: excess kurtosis 0
    assert _close(r.histograms["v_normal"].excess_kurtosis, 0.0, 4)  # k = 4


def test_exact_method_does_not_depend_on_density():
    """In the exact Boltzmann equation the density only sets the time scale: n = 0.1 and
    n = 10 (3 x the collisions: the axial correlation time grows with n) agree with each
    other and with the regression reference at n = 1 (helpers.REGRESSION_REF,
    8e7 collisions) within k = 4 error bars: 0.36 % at n = 0.1, 0.5 % at n = 10 (the
    old pairwise comparison at 4e6 each allowed 0.9 %). See also the slow test below."""
    from helpers import REGRESSION_REF

    a = dsmc.run(Scene(0.5, density=0.1), 4_000_000, replicas=8, seed=5, workers=2)
    b = dsmc.run(Scene(0.5, density=10.0), 12_000_000, replicas=8, seed=6, workers=2)
    for q in ("gamma_T", "gamma_R"):
        x, y = getattr(a, q), getattr(b, q)
        assert abs(x.deviation(y)) <= 4  # k = 4
        ref, ref_err = REGRESSION_REF[q]
        for est in (x, y):
            assert _close(est, ref, 4, ref_err)  # k = 4
            assert est.error < 0.0015 * ref
    # at large density the axial velocity relaxes only by rotation: in collisions, its
    # correlation time grows with n and the error bar with it
    assert b.autocorrelation_time["gamma_T"].collisions > 3 * a.autocorrelation_time["gamma_T"].collisions
    # (blocking error: less noisy than the spread of 8 replica means; per collision, b ran 3 x longer)
    assert (b.autocorrelation_time["gamma_T"].error_blocking * math.sqrt(3)
            > 1.5 * a.autocorrelation_time["gamma_T"].error_blocking)


def test_frozen_rate_is_biased_in_a_density_dependent_way():
    # the paper's scheme (waiting time from the rate at the start of the flight). Measured
    # by benchmarks/dsmc_frozen_density.py (4e6 collisions x 8 replicas, seed 1), gamma_T:
    # n = 0.01: 0.5878(9), 0.1: 0.5847(6), 1: 0.5601(5), 10: 0.4935(8), 100: 0.487(6) against
    # the exact 0.5184(5), 0.5190(5), 0.5183(6), 0.5198(13), 0.522(11); gamma_R barely moves
    exact = dsmc.run(Scene(0.5, density=1.0), 2_000_000, replicas=8, seed=7, workers=2)
    low = dsmc.run(Scene(0.5, density=0.1), 2_000_000, replicas=8, seed=8, workers=2, rate="frozen")
    high = dsmc.run(Scene(0.5, density=10.0), 2_000_000, replicas=8, seed=9, workers=2, rate="frozen")
    assert low.gamma_T.deviation(exact.gamma_T) > 10  # k = 10: biased upwards at low density
    assert high.gamma_T.deviation(exact.gamma_T) < -10  # k = 10: downwards at high density
    # and by the measured amounts (the benchmark's runs above, other seeds): k = 4
    assert abs(low.gamma_T.value - 0.5847) <= 4 * math.hypot(low.gamma_T.error, 0.0006)  # k = 4
    assert abs(high.gamma_T.value - 0.4935) <= 4 * math.hypot(high.gamma_T.error, 0.0008)  # k = 4
    assert dict(low.provenance.parameters)["rate"] == "frozen"


# REGRESSION VALUES, produced by the DSMC itself (not an independent reference): the
# deviations DSMC - theory (Gaussian ansatz) with 2e8 collisions, 16 replicas, seed 11,
# rate exact, density 1, workers 2, needlebath 0.1.0, i.e.
#   dsmc.run(Scene(alpha, m, I), 200_000_000, replicas=16, seed=11) - theory.solve(...)
# (value, one standard error). Relative: -0.19 % / -0.02 % at M = m; -1.14 % / -0.59 % for the
# light needle m/M = 5 (docs/physics.md "DSMC of the homogeneous Boltzmann equation": "a few 0.1 % at M = m, about 1 % for m/M = 5").
REGRESSION_DEVIATION = {
    # (alpha, m/M, I): (gamma_T dev, err, gamma_R dev, err)
    (0.5, 1.0, 1 / 12): (-0.000989, 0.000086, -0.000088, 0.000086),
    (0.5, 5.0, 1 / 12): (-0.002738, 0.000029, -0.001261, 0.000031),
}


#: The independent bound (docs/physics.md "The Gaussian ansatz", Piasecki & Viot): the exact Boltzmann equation departs
#: from the Gaussian theory by a few 0.1 % at M = m and about 1 % for the light needle.
DOCUMENTED_DEVIATION = {1.0: 0.003, 5.0: 0.012}


@pytest.mark.parametrize("key", sorted(REGRESSION_DEVIATION))
def test_deviation_from_theory_is_the_documented_one(key):
    alpha, m, inertia = key
    scene = Scene(alpha, mass_ratio=m, inertia=inertia)
    th = theory.solve(scene)
    r = dsmc.run(scene, 8_000_000, replicas=8, seed=12, workers=2)
    # regression: the deviation the DSMC itself measured with 25 x the statistics
    dev_t, err_t, dev_r, err_r = REGRESSION_DEVIATION[key]
    assert abs((r.gamma_T.value - th.gamma_T) - dev_t) <= 4 * math.hypot(r.gamma_T.error, err_t)  # k = 4
    assert abs((r.gamma_R.value - th.gamma_R) - dev_r) <= 4 * math.hypot(r.gamma_R.error, err_r)  # k = 4
    # independent: within the documented deviation from the theory plus k = 4 error bars
    # (0.3 % at M = m: a 1 % error of the DSMC fails; 1.2 % at m/M = 5), and the light
    # needle's deviation is really there (> 0.5 %, measured 1.14 %)
    bound = DOCUMENTED_DEVIATION[m]
    for q in ("gamma_T", "gamma_R"):
        est, ref = getattr(r, q), getattr(th, q)
        assert abs(est.value / ref - 1) <= bound + 4 * est.error / ref  # k = 4
    if m == 5.0:
        assert r.gamma_T.value / th.gamma_T - 1 < -0.005


def test_collision_frequency_matches_the_gaussian_formula():
    # nu = n L sqrt(2/pi) s0 J1 at the measured gammas; the Gaussian ansatz is off by a
    # few 0.1 % at most here (measured: +0.04 % at M = m, -0.1 % at m/M = 5)
    for scene, seed in ((Scene(0.5, density=2.0), 13), (Scene(0.5, mass_ratio=5.0), 14)):
        r = dsmc.run(scene, 2_000_000, replicas=8, seed=seed, workers=2)
        nu = theory.collision_frequency(scene, r.gamma_T.value, r.gamma_R.value)
        assert abs(r.collision_frequency.value - nu) <= 4 * r.collision_frequency.error + 0.003 * nu  # k = 4


@pytest.mark.slow
def test_density_dependence_of_the_exact_method_long():
    # 1e8 collisions per density; documents whatever residual n dependence there is
    out = {}
    for n, seed in ((0.01, 21), (1.0, 22), (100.0, 23)):
        out[n] = dsmc.run(Scene(0.5, density=n), 100_000_000, replicas=16, seed=seed, workers=None)
    for q in ("gamma_T", "gamma_R"):
        assert abs(getattr(out[0.01], q).deviation(getattr(out[1.0], q))) <= 4  # k = 4
        assert abs(getattr(out[100.0], q).deviation(getattr(out[1.0], q))) <= 4  # k = 4


@pytest.mark.slow
def test_gamma_T_of_slowly_turning_needle_is_the_disk_value_long():
    # I = 1e3: k = 1.25e-4, the theory is the disk value to 1e-4; the axial velocity relaxes
    # only through rotation (correlation time ~ 1e3 collisions), so this needs a long run
    alpha, m = 0.5, 1.0
    expect = (1 + alpha) / (2 + (1 - alpha) * m)
    r = dsmc.run(Scene(alpha, mass_ratio=m, inertia=1e3), 100_000_000, replicas=16, seed=24, workers=None)
    assert _close(r.gamma_T, expect, 4, ref_err=1e-4)  # k = 4


@pytest.mark.slow
def test_paper_scenes_within_one_percent_of_theory_long():
    # the paper: "the discrepancy between simulation and theory is never greater than 1 %"
    # (Figs 2-3, M = m); measured by benchmarks/dsmc_vs_theory.py (2e7 x 8, seed 1): at most
    # 0.35 % at M = m, 0.75 % at m/M = 100 (alpha = 0.9)
    scenes = [Scene(a / 10, 1.0, inertia) for inertia in (1 / 12, 1 / 16) for a in range(11)]
    for scene in scenes + [Scene(0.9, m, 1 / 12) for m in (0.01, 0.1, 1.0, 10.0, 100.0)]:
        r = dsmc.run(scene, 20_000_000, replicas=8, seed=1, workers=None)
        th = theory.solve(scene)
        assert abs(r.gamma_T.value / th.gamma_T - 1) < 0.01
        assert abs(r.gamma_R.value / th.gamma_R - 1) < 0.01
