"""Error bars, burn-in, robustness and scaling of dsmc.run / dsmc.relax."""

import math

import numpy as np
import pytest

from needlebath import dsmc
from needlebath.dsmc import contact as K
from needlebath.dsmc import plan as dsmc_plan, replica
from needlebath._rng import seed_states
from needlebath import InputError, Scene
from needlebath.theory import solve

from helpers import REGRESSION_REF



def test_error_bars_with_four_replicas_cover():
    """120 seeds x 4 replicas x 25k collisions: count |x - ref| > 3 sigma over both gammas.

    With honest Gaussian errors P(outside 3 sigma) = 0.27 %, so 240 checks expect 0.65
    outside and P(X >= 5) = 7.5e-4 (Poisson). The replica error alone (3 degrees of
    freedom) under-covers: on seeds 100-219 it left 16 of 240 outside (the max: 1)."""
    outside = outside_replica_only = 0
    methods = set()
    for seed in range(120):
        r = dsmc.run(Scene(0.5), 100_000, replicas=4, seed=seed)
        for q in ("gamma_T", "gamma_R"):
            est = getattr(r, q)
            ref, ref_err = REGRESSION_REF[q]
            methods.add(r.error_bars[q]["method"])
            if abs(est.value - ref) > 3 * math.hypot(est.error, ref_err):  # k = 3
                outside += 1
            if abs(est.value - ref) > 3 * math.hypot(r.error_bars[q]["replica_error"], ref_err):
                outside_replica_only += 1
    assert outside <= 4  # binomial tolerance above
    assert outside_replica_only > outside  # the test sees the under-coverage it guards against
    assert "blocking" in methods  # the max() did act


def test_regression_reference_is_within_the_documented_deviation_of_theory():
    """The independent check of REGRESSION_REF: within the few 0.1 % (0.3 %) by which the
    exact Boltzmann equation departs from the Gaussian theory at M = m (docs/physics.md "The Gaussian ansatz")."""
    th = solve(Scene(0.5))
    for q in ("gamma_T", "gamma_R"):
        assert abs(REGRESSION_REF[q][0] / getattr(th, q) - 1) <= 0.003


@pytest.mark.parametrize("start", [(3.0, 0.1), (0.05, 2.0)])
def test_stationary_result_does_not_depend_on_the_start(start):
    """Started far from the stationary state (hot and not turning; cold and spinning) with
    the automatic burn-in, the run agrees with the regression reference (started at the
    theory's state) within k = 4 combined error bars (~0.1 %). Measured: -2.2 and +0.2
    sigma from (3, 0.1), +0.9 and -0.2 from (0.05, 2)."""
    r = dsmc.run(Scene(0.5), 4_000_000, replicas=16, seed=31, start=start)
    assert r.burn_in_plan["start"] == list(start) and r.burn_in_plan["start_rule"] == "given"
    assert not r.burn_in_plan["rule"].startswith("given")  # the automatic burn-in
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        ref, ref_err = REGRESSION_REF[q]
        assert abs(est.value - ref) <= 4 * math.hypot(est.error, ref_err)  # k = 4
        assert est.error < 0.0015


def test_error_bar_record_and_disagreement_warning():
    r = dsmc.run(Scene(0.5), 200_000, replicas=3, seed=2)
    for q in ("gamma_T", "gamma_R"):
        info = r.error_bars[q]
        est = getattr(r, q)
        assert est.error == max(info["replica_error"], info["blocking_error"])
        assert info["method"] in ("replicas", "blocking")
        assert info["degrees_of_freedom"] == (2 if info["method"] == "replicas"
                                              else r.autocorrelation_time[q].degrees_of_freedom)
        ratio = info["replica_error"] / info["blocking_error"]
        assert (any(w.startswith(q) and "differ" in w for w in r.warnings)
                == (not 0.5 <= ratio <= 2.0))
    d = r.to_dict()
    assert d["error_bars"]["gamma_T"]["method"] == r.error_bars["gamma_T"]["method"]
    assert isinstance(d["warnings"], list) and d["burn_in_collisions"] == r.burn_in_collisions == r.burn_in_plan["total_collisions"] / r.replicas
    # with many replicas the replica error is reported as is
    r16 = dsmc.run(Scene(0.5), 320_000, replicas=16, seed=2, workers=2)
    assert r16.error_bars["gamma_T"]["method"] == "replicas"
    assert r16.gamma_T.error == r16.error_bars["gamma_T"]["replica_error"]


def test_burn_in_uses_the_slowest_mode_and_starts_stationary():
    # light needle: the loss rate of gamma_T is 15 x faster than the slowest decay
    scene = Scene(0.9, mass_ratio=100.0)
    plan = dsmc.burn_in_plan(scene)
    th = solve(scene)
    assert plan["start"] == (th.gamma_T, th.gamma_R)
    sc = dsmc.time_scales(scene, th.gamma_T, th.gamma_R)
    assert plan["energy_time"] > 10 / sc["nu_T"]
    # from the bath temperature, the theory's relaxation has reached the stationary state
    # (within 1 %) at the end of the burn-in
    from needlebath.theory import relax
    end = relax(scene, 1.0, 1.0, [0.0, plan["time"]])
    assert end.gamma_T[-1] == pytest.approx(th.gamma_T, rel=1e-2)
    # and so has the DSMC ensemble itself (the old burn-in, 10/nu_T, left gamma_T = 0.62
    # against 0.096); the DSMC sits within ~1 % of the theory for light needles
    # (10 000 replicas: error bar 1 %; measured with 20 000: -0.5(7) % from the theory; the
    # 1 % allowance is the documented deviation of light needles from the Gaussian theory)
    ens = dsmc.relax(scene, 1.0, 1.0, [plan["time"]], replicas=10_000, seed=3)
    assert ens.gamma_T_err[0] < 0.012 * th.gamma_T
    assert abs(ens.gamma_T[0] - th.gamma_T) <= 4 * ens.gamma_T_err[0] + 0.01 * th.gamma_T  # k = 4
    r = dsmc.run(scene, 40_000, replicas=2, seed=1)
    assert r.burn_in_plan["start"] == [th.gamma_T, th.gamma_R]
    assert r.burn_in_plan["total_collisions"] >= 2 * dsmc_plan.MIN_BURN_IN_COLLISIONS * 0.9


@pytest.mark.parametrize("scene, why", [
    (Scene(0.5, density=1e300), "rotation"),
    (Scene(0.5, inertia=1e8), "barely turns"),
    (Scene(0.5, mass_ratio=1e-10), "m/M"),
    (Scene(0.5, density=1e-16), "too small"),
])
def test_absurd_burn_in_or_tiny_density_is_refused(scene, why):
    with pytest.raises(InputError, match=why):
        dsmc.run(scene, 1000, replicas=1)


def test_given_burn_in_is_counted_and_checked():
    r = dsmc.run(Scene(0.5), 20_000, replicas=2, seed=3, burn_in_time=50.0)
    assert r.burn_in_time == 50.0 and r.burn_in_plan["rule"] == "given time"
    assert r.cost.collisions == 20_000 and r.burn_in_collisions > 0
    with pytest.raises(InputError, match="burn-in would need"):
        dsmc.run(Scene(0.5), 1000, replicas=1, burn_in_time=1e12)


def test_burn_in_ends_exactly_at_burn_time():
    # the kernel cuts the straddling flight: time and accumulated time end at max_time
    st, rng = np.zeros(K.STATE_SIZE), seed_states(4, 1)[0].copy()
    st[K.S_VX], st[K.S_OMEGA] = 0.7, 2.0
    p = replica.kernel_params(Scene(0.5), "exact", 1e30, False)
    arrays = K.new_arrays(1)
    K.run_chunk(st, rng, p, *arrays, 10**6, 37.25, None)
    assert st[K.S_TIME] == 37.25 and arrays[0][K.A_TIME] == pytest.approx(37.25, rel=1e-13)
    assert st[K.S_THETA0] == st[K.S_THETA]


def test_tiny_density_kernel_terminates_with_theta_reduced():
    # each candidate turns the needle by ~1e16 rad: theta must stay small and finite
    st, rng = np.zeros(K.STATE_SIZE), seed_states(5, 1)[0].copy()
    st[K.S_VX], st[K.S_OMEGA] = 0.5, 3.0
    p = replica.kernel_params(Scene(0.5, density=1e-16), "exact", 1e300, False)
    arrays = K.new_arrays(1)
    assert K.run_chunk(st, rng, p, *arrays, 200, math.inf, None) == 200
    assert abs(st[K.S_THETA]) <= 2 * math.pi and arrays[1][K.C_ERROR] == 0


@pytest.mark.parametrize("frozen", [None, 1])
def test_nan_state_stops_the_kernel_with_a_flag(frozen):
    st, rng = np.zeros(K.STATE_SIZE), seed_states(6, 1)[0].copy()
    st[K.S_VX] = math.nan
    p = replica.kernel_params(Scene(0.5), "exact", 1.0, False)
    arrays = K.new_arrays(1)
    assert K.run_chunk(st, rng, p, *arrays, 100, math.inf, frozen) == 0
    assert arrays[1][K.C_ERROR] == K.ERR_NONFINITE
    sums = np.zeros((4, 3))
    assert K.relax_replica(st, rng, p, np.array([0.0, 1.0, 2.0]), *sums, frozen)[0] == -1


def test_nan_state_gives_a_clear_error_from_run_and_relax(monkeypatch):
    real = replica.initial_state

    def broken(*a):
        st = real(*a)
        st[K.S_OMEGA] = math.nan
        return st

    monkeypatch.setattr(replica, "initial_state", broken)
    with pytest.raises(InputError, match="non-finite"):
        dsmc.run(Scene(0.5), 1000, replicas=2)
    with pytest.raises(InputError, match="could not be drawn"):
        dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 1.0], replicas=3)


def test_relax_memory_inputs_and_provenance():
    rel = dsmc.relax(Scene(0.5), 1.0, 1.0, np.linspace(0, 0.01, 1_000_000), replicas=2, seed=1)
    assert rel.gamma_T.shape == (1_000_000,)
    with pytest.raises(InputError, match="replicas"):
        dsmc.run(Scene(0.5), 10**6, replicas=100_000)
    with pytest.raises(InputError, match="start"):
        dsmc.run(Scene(0.5), 1000, start=(1,))
    r = dsmc.relax(Scene(0.5), 2.0, 0.5, [0.0, 0.5, 1.0], replicas=200, seed=7, workers=2)
    from needlebath.result import Relaxation
    assert isinstance(r, Relaxation) and r.provenance.seed == 7 and r.cost.collisions > 0
    d = r.to_dict()
    assert d["seed"] == 7 and d["version"] and d["parameters"]["replicas"] == 200
    one = dsmc.relax(Scene(0.5), 2.0, 0.5, [0.0, 0.5, 1.0], replicas=200, seed=7, workers=1)
    np.testing.assert_array_equal(one.gamma_T, r.gamma_T)  # same numbers whatever the workers
    np.testing.assert_array_equal(one.gamma_R_err, r.gamma_R_err)
    # at t = 0 the ensemble is the initial Maxwellian: M v^2/(2T) = gamma_T0 Exp(1), sd 2
    assert abs(r.gamma_T[0] - 2.0) <= 4 * 2.0 / math.sqrt(200)  # k = 4
    assert r.gamma_T_err[0] == pytest.approx(2.0 / math.sqrt(200), rel=0.3)  # ~ 4 x its 7 % error


def test_huge_temperature_does_not_overflow():
    r = dsmc.run(Scene(0.5, temperature=1e300), 20_000, replicas=2, seed=1)
    assert all(math.isfinite(x) for x in (r.gamma_T.value, r.gamma_T.error,
                                          r.autocorrelation_time["gamma_T"].time))
    rel = dsmc.relax(Scene(0.5, temperature=1e300), 1.0, 1.0, [0.0, 1.0], replicas=4)
    assert np.all(np.isfinite(rel.gamma_T)) and np.all(np.isfinite(rel.gamma_T_err))


def test_temperature_only_scales_velocities_bit_exactly():
    # T = 4 doubles every velocity and halves every time, exactly in binary arithmetic:
    # the same seed gives the same gammas to the last bit, and the same times in L sqrt(M/T)
    a = dsmc.run(Scene(0.5, mass_ratio=2.0, temperature=1.0), 60_000, replicas=2, seed=5)
    b = dsmc.run(Scene(0.5, mass_ratio=2.0, temperature=4.0), 60_000, replicas=2, seed=5)
    assert a.gamma_T == b.gamma_T and a.gamma_R == b.gamma_R
    assert a.collision_frequency == b.collision_frequency
    assert a.burn_in_time == b.burn_in_time and a.cost.events == b.cost.events
    assert a.autocorrelation_time["gamma_R"].time == b.autocorrelation_time["gamma_R"].time


def test_fully_inelastic_needle_matches_theory():
    """alpha = 0 at M = m: the Gaussian theory within 0.5 % (the documented few 0.1 %;
    measured -0.09(19) % and -0.42(17) %) plus k = 4 error bars (the old allowance was
    1 % + 4 sigma). And the disk-tracer limit at alpha = 0 for a needle that cannot turn
    (I = 1e6, k -> 0): the normal velocity is the 1D tracer's, variance
    (1+alpha) M / (2M + (1-alpha) m) = 1/3 (Martin & Piasecki), read from the grid-time
    histogram (the axial component of a needle that does not turn relaxes only through
    rotation, so gamma_T at I = 1e3 had a large error bar: k = 4 came to ~26 %):
    k = 4 error bars, 0.36 % (measured -0.15(9) %)."""
    scene = Scene(0.0)
    r = dsmc.run(scene, 1_600_000, replicas=8, seed=9, workers=2)
    th = solve(scene)
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert abs(est.value - getattr(th, q)) <= 4 * est.error + 0.005 * getattr(th, q)  # k = 4 + 0.5 %
    disk = dsmc.run(Scene(0.0, inertia=1e6), 2_000_000, replicas=8, seed=10, workers=2,
                    histograms=True, burn_in_time=30.0)
    expect = 1.0 / (2.0 + 1.0)  # (1+alpha) M / (2M + (1-alpha) m), Martin & Piasecki
    var = disk.histograms["v_normal"].variance  # M = T = 1: the variance is gamma
    assert abs(var.value - expect) <= 4 * var.error  # k = 4
    assert var.error < 0.002 * expect


def test_progress_advances_per_chunk_and_counts_burn_in(monkeypatch):
    monkeypatch.setattr(replica, "CHUNK", 5000)
    seen = []
    r = dsmc.run(Scene(0.5), 30_000, replicas=1, seed=1, workers=1, progress=seen.append)
    assert len(seen) >= 6 and seen == sorted(seen) and seen[-1] == 1.0
    # the burn-in (>= 1000 collisions) is part of the total: the first report is during it
    # or just after it, below 1000 / 31000 of the measured work
    assert seen[0] <= (r.burn_in_collisions + 5000) / (30_000 + r.burn_in_collisions) + 1e-12
