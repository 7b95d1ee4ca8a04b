"""The numba kernel against the plain-Python reference of the same algorithm: the same
trajectory step by step (shared random stream), the same statistics, the same blocking."""

import math

import numpy as np
import pytest

from needlebath.dsmc import kernel as K
from needlebath.dsmc.analysis import blocking, blocking_from_levels
from needlebath.dsmc.reference import flux_integral, simulate
from needlebath.dsmc.rng import seed_states
from needlebath.scene import Scene


def _kernel_setup(scene, rate, h=1e30, seed=3):
    rng = seed_states(seed, 1)[0].copy()
    r = np.random.default_rng(seed)
    st = np.zeros(K.STATE_SIZE)
    st[K.S_VX], st[K.S_VY] = r.normal(size=2)
    st[K.S_OMEGA] = r.normal() / math.sqrt(scene.inertia)
    st[K.S_THETA] = st[K.S_THETA0] = r.uniform(0, 2 * math.pi)
    p = np.zeros(K.PARAM_SIZE)
    p[K.P_N], p[K.P_M], p[K.P_I] = scene.density, scene.mass_ratio, scene.inertia
    p[K.P_ALPHA], p[K.P_T], p[K.P_H] = scene.alpha, scene.temperature, h
    p[K.P_VMAX] = p[K.P_WMAX] = 6.0
    return st, rng, p, (None if rate == "exact" else 1)


@pytest.mark.parametrize("rate", ["exact", "frozen"])
@pytest.mark.parametrize("scene", [Scene(0.5), Scene(0.3, mass_ratio=5.0, inertia=1 / 16, density=3.0)])
def test_kernel_follows_reference_step_by_step(scene, rate):
    st, rng, p, frozen = _kernel_setup(scene, rate)
    ref = simulate(scene, 150, rng.copy(), st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA],
                   rate=rate, trajectory=True)
    arrays = K.new_arrays(4)
    for step, expect in enumerate(ref["trajectory"]):
        K.run_chunk(st, rng, p, *arrays, 1, math.inf, frozen)
        got = (st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA])
        # the kernel's sincos differs from libm by ~1 ulp, and collisions amplify rounding
        # (chaotic dynamics): tight on the first steps, looser later; the random draws
        # (candidate counts below) must agree all the way
        tol = 1e-10 if step < 40 else 1e-6
        np.testing.assert_allclose(got, expect, rtol=tol, atol=tol, err_msg=f"step {step}")
    assert arrays[1][K.C_CAND] == ref["candidates"]
    assert arrays[0][K.A_TIME] == pytest.approx(ref["time"], rel=1e-6)
    assert arrays[0][K.A_ET] == pytest.approx(ref["sum_et"], rel=1e-6)


def test_kernel_sincos_accuracy():
    # the kernel's sin/cos (Cody-Waite + fdlibm polynomials) against libm on its range
    import numba

    @numba.njit
    def both(x):
        out = np.empty((x.size, 2))
        for i in range(x.size):
            out[i, 0], out[i, 1] = K._sincos(x[i])
        return out

    x = np.concatenate([np.linspace(-20, 20, 100_001), np.random.default_rng(1).uniform(-1e4, 1e4, 100_000)])
    sc = both(x)
    # |x| <= 1e4: a few ulp of the argument-reduced value, well inside 4e-15
    assert np.max(np.abs(sc[:, 0] - np.sin(x))) < 4e-15
    assert np.max(np.abs(sc[:, 1] - np.cos(x))) < 4e-15


def test_frozen_flux_closed_form_matches_quadrature():
    import numba

    @numba.njit
    def closed(w0, om, sd):
        return K._mean_abs_gap_integral(w0, om, sd)

    for w0, om, sd in [(0.3, 2.0, 1.0), (-1.2, 0.5, 0.3), (0.0, 1e-7, 1.0), (2.0, -30.0, 2.0), (0.1, 3e-5, 0.5)]:
        assert closed(w0, om, sd) == pytest.approx(flux_integral(w0, om, sd), rel=1e-9)


def test_kernel_statistics_match_reference():
    # independent streams: reference (slow) 60k collisions against the kernel's 2e6;
    # both are time averages, errors from 12 replicas each
    scene = Scene(0.4, mass_ratio=2.0, inertia=1 / 12, density=1.0)
    ref_t, ref_r, ker_t, ker_r = [], [], [], []
    for i in range(12):
        st, rng, p, frozen = _kernel_setup(scene, "exact", seed=100 + i)
        # burn-in with the kernel, then the reference continues from the same state
        arrays = K.new_arrays(4)
        K.run_chunk(st, rng, p, *arrays, 2000, math.inf, frozen)
        out = simulate(scene, 5000, rng.copy(), st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA])
        ref_t.append(out["sum_et"] / out["time"])
        ref_r.append(2 * out["sum_er"] / out["time"] / 1.0)
        arrays = K.new_arrays(4)
        rng2 = seed_states(500 + i, 1)[0].copy()
        K.run_chunk(st, rng2, p, *arrays, 200_000, math.inf, frozen)
        ker_t.append(arrays[0][K.A_ET] / arrays[0][K.A_TIME])
        ker_r.append(2 * arrays[0][K.A_ER] / arrays[0][K.A_TIME])
    for ref, ker in ((ref_t, ker_t), (ref_r, ker_r)):
        diff = np.mean(ref) - np.mean(ker)
        err = math.hypot(np.std(ref, ddof=1), np.std(ker, ddof=1)) / math.sqrt(12)
        assert abs(diff) <= 4 * err  # k = 4


def test_kernel_blocking_matches_numpy_blocking_of_reference_bins():
    scene = Scene(0.6, density=2.0)
    h = 0.37
    st, rng, p, frozen = _kernel_setup(scene, "exact", h=h)
    ref = simulate(scene, 20_000, rng.copy(), st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA],
                   bin_width=h)
    arrays = K.new_arrays(4)
    K.run_chunk(st, rng, p, *arrays, 20_000, math.inf, frozen)
    assert arrays[1][K.C_BINS] == len(ref["bins_t"])
    for q, key in enumerate(("bins_t", "bins_r")):
        a = blocking_from_levels(arrays[2][q])
        b = blocking(np.array(ref[key]))
        n = min(a["n_blocks"].size, b["n_blocks"].size)
        np.testing.assert_array_equal(a["n_blocks"][:n], b["n_blocks"][:n])
        np.testing.assert_allclose(a["var_of_mean"][:n], b["var_of_mean"][:n], rtol=1e-6)


@pytest.mark.parametrize("rate", ["exact", "frozen"])
def test_relax_kernel_matches_reference_trajectory(rate):
    scene = Scene(0.4, mass_ratio=0.7, inertia=1 / 12, density=1.5)
    st, rng, p, frozen = _kernel_setup(scene, rate, seed=9)
    ref = simulate(scene, 60, rng.copy(), st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA],
                   rate=rate, trajectory=True)
    t_coll = np.array(ref["collision_times"])
    times = np.sort(np.concatenate([[0.0], np.random.default_rng(1).uniform(0, t_coll[30], 25)]))
    e0 = (0.5 * (st[K.S_VX] ** 2 + st[K.S_VY] ** 2), 0.5 * scene.inertia * st[K.S_OMEGA] ** 2)
    sums = np.zeros((4, times.size))  # ensemble sums of E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 (T = 1)
    K.relax_replica(st, rng, p, times, *sums, frozen)
    out_t, out_r = sums[0], sums[2]
    np.testing.assert_allclose(sums[1], out_t ** 2, rtol=1e-14)
    np.testing.assert_allclose(sums[3], out_r ** 2, rtol=1e-14)
    for j, t in enumerate(times):
        k = np.searchsorted(t_coll, t, side="right")  # collisions strictly before t
        if k == 0:
            expect = e0
        else:
            vx, vy, om, _ = ref["trajectory"][k - 1]
            expect = (0.5 * (vx * vx + vy * vy), 0.5 * scene.inertia * om * om)
        assert out_t[j] == pytest.approx(expect[0], rel=1e-8)
        assert out_r[j] == pytest.approx(expect[1], rel=1e-8)
