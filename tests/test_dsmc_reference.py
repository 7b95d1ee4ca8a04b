"""The numba kernel against the independent plain-Python reference (``needlebath.reference.dsmc``:
numpy's generator, the constant bound B, plain rejection), held to it statistically; the
kernel's time-grid bookkeeping (blocking bins, relaxation samples) against its own
trajectory, rebuilt in numpy."""

import math

import numpy as np
import pytest
from scipy import stats

from needlebath.dsmc import contact as K
from needlebath.stats import blocking, blocking_from_levels
from needlebath.reference.dsmc import collision, flux_integral, simulate
from needlebath._rng import seed_states
from needlebath.scene import Scene


def _params(scene, h=1e30):
    p = np.zeros(K.PARAM_SIZE)
    p[K.P_N], p[K.P_M], p[K.P_I] = scene.density, scene.mass_ratio, scene.inertia
    p[K.P_ALPHA], p[K.P_T], p[K.P_H] = scene.restitution, scene.temperature, h
    p[K.P_VMAX] = p[K.P_WMAX] = 6.0
    return p


def _state(vx, vy, omega, theta):
    st = np.zeros(K.STATE_SIZE)
    st[K.S_VX], st[K.S_VY], st[K.S_OMEGA] = vx, vy, omega
    st[K.S_THETA] = st[K.S_THETA0] = theta
    return st


def _frozen(rate):
    return None if rate == "exact" else 1


def _kernel_one_collision(scene, start, rate, samples, seed):
    """(flight, vx, vy, omega) after one kernel collision from ``start``, ``samples`` times
    (the state is reset each time, the stream continues: independent samples)."""
    p = _params(scene)
    rng = seed_states(seed, 1)[0].copy()
    out = np.empty((samples, 4))
    arrays = K.new_arrays(4)
    st = _state(*start)
    fresh = st.copy()
    elapsed = 0.0
    for i in range(samples):
        st[:] = fresh
        K.run_chunk(st, rng, p, *arrays, 1, math.inf, _frozen(rate))
        out[i] = arrays[0][K.A_TIME] - elapsed, st[K.S_VX], st[K.S_VY], st[K.S_OMEGA]
        elapsed = arrays[0][K.A_TIME]
    return out


def _reference_one_collision(scene, start, rate, samples, seed):
    rng = np.random.default_rng(seed)
    out = np.empty((samples, 4))
    for i in range(samples):
        c = collision(rng, scene, *start, rate=rate)
        out[i] = c["flight"], c["vx"], c["vy"], c["omega"]
    return out


#: A fast needle side-on to its velocity at the start (v.u_perp = 0: the rate grows as it
#: turns, omega t ~ 2 rad per flight at n L^2 = 0.3), a fast-turning one, a slow one, and
#: a light needle in a dense bath.
ONE_COLLISION_CASES = [
    (Scene(0.5, mass_ratio=1.0, inertia=1 / 12, density=0.3), (2.0, 0.0, 3.0, 0.0)),
    (Scene(0.5, mass_ratio=1.0, inertia=1 / 12, density=0.3), (0.4, -0.2, 9.0, 0.3)),
    (Scene(0.8, mass_ratio=0.2, inertia=1 / 16, density=1.0), (1.5, 0.7, -0.5, 2.0)),
    (Scene(0.3, mass_ratio=5.0, inertia=1 / 12, density=3.0), (0.1, 0.05, 2.0, -1.0)),
]


@pytest.mark.parametrize("case, rate", [(0, "exact"), (1, "exact"), (2, "exact"), (3, "exact"),
                                        (0, "frozen"), (3, "frozen")])
def test_one_collision_law_matches_reference(case, rate):
    """From a fixed needle state, the law of (free flight, velocities after the collision)
    of the kernel (100 000 samples) equals the reference's (40 000): two-sample KS tests
    on each marginal at significance 1e-3, and the means of the flight and of the
    energies after the collision within k = 4 combined standard errors (~0.6 % of the
    flight's mean: 4 of them are 2.4 %)."""
    scene, start = ONE_COLLISION_CASES[case]
    ker = _kernel_one_collision(scene, start, rate, 100_000, seed=11 + case)
    ref = _reference_one_collision(scene, start, rate, 40_000, seed=211 + case)
    for j in range(4):
        assert stats.ks_2samp(ker[:, j], ref[:, j]).pvalue > 1e-3, (j, rate)
    for f in (lambda x: x[:, 0], lambda x: 0.5 * (x[:, 1] ** 2 + x[:, 2] ** 2),
              lambda x: 0.5 * scene.inertia * x[:, 3] ** 2):
        a, b = f(ker), f(ref)
        err = math.hypot(a.std(ddof=1) / math.sqrt(a.size), b.std(ddof=1) / math.sqrt(b.size))
        assert abs(a.mean() - b.mean()) <= 4 * err  # k = 4


def test_frozen_and_exact_flights_differ_for_a_turning_needle():
    """Negative control: for the needle side-on at the start the frozen-rate flight law is
    not the exact one, and the test above tells them apart (KS p < 1e-6)."""
    scene, start = ONE_COLLISION_CASES[0]
    ker = _kernel_one_collision(scene, start, "exact", 20_000, seed=11)
    ref = _reference_one_collision(scene, start, "frozen", 6000, seed=211)
    assert stats.ks_2samp(ker[:, 0], ref[:, 0]).pvalue < 1e-6


def test_frozen_flux_closed_form_matches_quadrature():
    import numba

    @numba.njit
    def closed(w0, om, sd):
        return K._mean_abs_gap_integral(w0, om, sd)

    for w0, om, sd in [(0.3, 2.0, 1.0), (-1.2, 0.5, 0.3), (0.0, 1e-7, 1.0), (2.0, -30.0, 2.0), (0.1, 3e-5, 0.5)]:
        assert closed(w0, om, sd) == pytest.approx(flux_integral(w0, om, sd), rel=1e-9)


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


def test_kernel_statistics_match_reference():
    """Stationary time averages: the reference (slow) over 16 replicas x 4000 collisions
    against the kernel's 16 x 200 000, both from the same burnt-in states, independent
    streams; k = 4 combined standard errors over replicas."""
    scene = Scene(0.4, mass_ratio=2.0, inertia=1 / 12, density=1.0)
    p = _params(scene)
    ref_t, ref_r, ker_t, ker_r = [], [], [], []
    rngs = seed_states(100, 32)
    for i in range(16):
        r = np.random.default_rng(i)
        st = _state(*r.normal(size=2), r.normal() / math.sqrt(scene.inertia), r.uniform(0, 2 * math.pi))
        K.run_chunk(st, rngs[i].copy(), p, *K.new_arrays(4), 2000, math.inf, None)  # burn-in
        out = simulate(scene, 4000, 1000 + i, st[K.S_VX], st[K.S_VY], st[K.S_OMEGA], st[K.S_THETA])
        ref_t.append(out["sum_et"] / out["time"])
        ref_r.append(2 * out["sum_er"] / out["time"])
        arrays = K.new_arrays(4)
        K.run_chunk(st, rngs[16 + i].copy(), p, *arrays, 200_000, math.inf, None)
        ker_t.append(arrays[0][K.A_ET] / arrays[0][K.A_TIME])
        ker_r.append(2 * arrays[0][K.A_ER] / arrays[0][K.A_TIME])
    for ref, ker in ((ref_t, ker_t), (ref_r, ker_r)):
        diff = np.mean(ref) - np.mean(ker)
        err = math.hypot(np.std(ref, ddof=1), np.std(ker, ddof=1)) / math.sqrt(16)
        assert abs(diff) <= 4 * err  # k = 4


def _kernel_trajectory(scene, collisions, h, seed, rate="exact"):
    """Step the kernel one collision at a time: its blocking accumulator and the list of
    (collision time, E_T, E_R during the flight that ended there)."""
    p = _params(scene, h)
    st = _state(0.3, -0.8, 1.7, 0.4)
    rng = seed_states(seed, 1)[0].copy()
    arrays = K.new_arrays(4)
    flights = []
    for _ in range(collisions):
        e = (0.5 * (st[K.S_VX] ** 2 + st[K.S_VY] ** 2), 0.5 * scene.inertia * st[K.S_OMEGA] ** 2)
        K.run_chunk(st, rng, p, *arrays, 1, math.inf, _frozen(rate))
        flights.append((st[K.S_TIME], *e))
    return arrays, flights, p


def _bins(flights, h):
    """Time averages of E_T, E_R over the complete bins [k h, (k+1) h) (plain numpy)."""
    t_end = np.array([f[0] for f in flights])
    t_start = np.concatenate([[0.0], t_end[:-1]])
    nb = int(t_end[-1] // h)
    edges = h * np.arange(nb + 1)
    out = np.zeros((2, nb))
    for (t0, t1, et, er) in zip(t_start, t_end, *np.array([f[1:] for f in flights]).T):
        lo, hi = np.maximum(edges[:-1], t0), np.minimum(edges[1:], t1)
        overlap = np.maximum(hi - lo, 0.0)
        out[0] += et * overlap / h
        out[1] += er * overlap / h
    return out


def test_kernel_blocking_matches_numpy_blocking_of_its_bins():
    scene = Scene(0.6, density=2.0)
    h = 0.37
    arrays, flights, _ = _kernel_trajectory(scene, 6000, h, seed=3)
    bins = _bins(flights, h)
    assert arrays[1][K.C_BINS] == bins.shape[1]
    for q in range(2):
        a = blocking_from_levels(arrays[2][q])
        b = blocking(bins[q])
        n = min(a["n_blocks"].size, b["n_blocks"].size)
        np.testing.assert_array_equal(a["n_blocks"][:n], b["n_blocks"][:n])
        np.testing.assert_allclose(a["var_of_mean"][:n], b["var_of_mean"][:n], rtol=1e-6)


@pytest.mark.parametrize("rate", ["exact", "frozen"])
def test_relax_kernel_samples_its_own_trajectory(rate):
    """relax_replica's samples at set times equal the energies of the same stream's
    trajectory (stepped one collision at a time) at those times."""
    scene = Scene(0.4, mass_ratio=0.7, inertia=1 / 12, density=1.5)
    _, flights, p = _kernel_trajectory(scene, 60, 1e30, seed=9, rate=rate)
    t_coll = np.array([f[0] for f in flights])
    times = np.sort(np.concatenate([[0.0], np.random.default_rng(1).uniform(0, t_coll[30], 25)]))
    st = _state(0.3, -0.8, 1.7, 0.4)
    rng = seed_states(9, 1)[0].copy()
    sums = np.zeros((4, times.size))  # ensemble sums of E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 (T = 1)
    K.relax_replica(st, rng, p, times, *sums, _frozen(rate))
    np.testing.assert_allclose(sums[1], sums[0] ** 2, rtol=1e-14)
    np.testing.assert_allclose(sums[3], sums[2] ** 2, rtol=1e-14)
    for j, t in enumerate(times):
        k = np.searchsorted(t_coll, t, side="right")  # collisions strictly before t
        expect = flights[k][1:] if k < len(flights) else None
        assert sums[0][j] == pytest.approx(expect[0], rel=1e-8)
        assert sums[2][j] == pytest.approx(expect[1], rel=1e-8)
