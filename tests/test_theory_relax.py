"""Relaxation ODEs of the Gaussian energy balance, and the mean collision frequency."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from needlebath import InputError, Scene
from needlebath.theory import collision_frequency, relax, solve
from needlebath.theory.relaxation import energy_balance, jacobian, rates, relaxation_times

SCENES = [Scene(0.5, 1.0, 1 / 12), Scene(0.2, 1e-4, 1 / 12), Scene(0.9, 1e3, 1e-4),
          Scene(0.0, 1e-6, 1e-4), Scene(0.5, 1e6, 1e3, density=3.0), Scene(0.7, 0.3, 2.0, temperature=2.5)]


def mc_energy_rates(scene, gamma_T, gamma_R, samples, seed):
    """d<E_T>/dt, d<E_R>/dt by Monte Carlo of the collision rule itself (docs/physics.md "Collision rule"):
    rate = n L E_lambda E[|g| Delta E], lambda uniform on the needle, v_n, Y, omega
    Gaussian; physical time units. Returns means and standard errors."""
    rng = np.random.default_rng(seed)
    M, L, T, m, I, n, alpha = 1.0, 1.0, scene.temperature, scene.mass_ratio, scene.inertia, scene.density, scene.alpha
    lam = rng.uniform(-L / 2, L / 2, samples)
    v_n = rng.normal(0, math.sqrt(gamma_T * T / M), samples)
    omega = rng.normal(0, math.sqrt(gamma_R * T / I), samples)
    Y = rng.normal(0, math.sqrt(T / m), samples)
    g = v_n - Y + lam * omega
    J = -(1 + alpha) * g / (1 / m + 1 / M + lam**2 / I)
    dET = J * v_n + J**2 / (2 * M)
    dER = lam * J * omega + lam**2 * J**2 / (2 * I)
    wT = n * L * np.abs(g) * dET
    wR = n * L * np.abs(g) * dER
    return (wT.mean(), wT.std() / math.sqrt(samples)), (wR.mean(), wR.std() / math.sqrt(samples))


@pytest.mark.parametrize("scene", [Scene(0.5, 1.0, 1 / 12, density=3.0, temperature=2.5),
                                   Scene(0.2, 4.0, 0.05, density=0.7)])
def test_rates_match_monte_carlo_of_the_collision_rule(scene):
    """The prefactors of the lead's ODEs (faces, L^2/4, time units) against a direct
    Monte Carlo of E[|g| Delta E] with the collision rule; k = 4 standard errors."""
    gamma_T, gamma_R = 1.7, 0.4  # far from stationary: both rates O(1)
    (eT, sT), (eR, sR) = mc_energy_rates(scene, gamma_T, gamma_R, 2_000_000, seed=11)
    dgT, dgR = rates(scene, gamma_T, gamma_R)
    T = scene.temperature
    tau = math.sqrt(1.0 / T)  # reduced time unit L sqrt(M/T) in physical time
    # d<E_T>/dt = T d gamma_T/dt ; d<E_R>/dt = (T/2) d gamma_R/dt (physical time)
    assert abs(T * dgT / tau - eT) <= 4 * sT  # k = 4
    assert abs(0.5 * T * dgR / tau - eR) <= 4 * sR  # k = 4
    assert sT < 0.01 * abs(eT) and sR < 0.01 * abs(eR)  # the test has resolving power


@pytest.mark.parametrize("scene", SCENES)
def test_stationary_point_of_odes_is_eqs_14_15(scene):
    """At gamma = solve(scene) both gain and loss balance: rates vanish to rounding."""
    r = solve(scene)
    dT, dR = rates(scene, r.gamma_T, r.gamma_R)
    tT, tR = relaxation_times(scene, r.gamma_T, r.gamma_R)
    # relative to the loss term gamma/tau of each balance
    assert abs(dT) * tT / r.gamma_T <= 1e-12
    assert abs(dR) * tR / r.gamma_R <= 1e-12
    # and away from it they do not vanish
    dT, dR = rates(scene, 1.2 * r.gamma_T, r.gamma_R)
    assert dT * tT / r.gamma_T < -1e-3


@pytest.mark.parametrize("scene", SCENES)
def test_relax_reaches_solve(scene):
    r = solve(scene)
    tT, tR = relaxation_times(scene, r.gamma_T, r.gamma_R)
    t_end = 200 * max(tT, tR)
    rel = relax(scene, 1.0, 1.0, [0.0, t_end])
    assert rel.gamma_T[0] == 1.0 and rel.gamma_R[0] == 1.0
    assert rel.gamma_T[-1] == pytest.approx(r.gamma_T, rel=1e-8)
    assert rel.gamma_R[-1] == pytest.approx(r.gamma_R, rel=1e-8)


def collision_integral_rates(scene, gamma_T, gamma_R, nodes=None):
    """d gamma_T/dt, d gamma_R/dt (T = 1, time in L sqrt(M/T)) by quadrature over the
    needle of the collision integral itself, sharing no code with ``theory``:
    d<E>/dt = n int dlambda E[|g| Delta E], with the Gaussian ansatz (v_n, omega, Y
    independent normals), g = v_n - Y + lambda omega ~ N(0, s^2), J = -c g with
    c = (1 + alpha)/(1/m + 1/M + lambda^2/I), Delta E_T = J v_n + J^2/(2M),
    Delta E_R = lambda J omega + lambda^2 J^2/(2I); the Gaussian moments
    E[|g| g X] = Cov(X, g) E|g|^3 / s^2 and E|g|^3 = 2 sqrt(2/pi) s^3. The integrand is
    smooth in lambda: 60-node Gauss-Legendre (checked against adaptive quad below), or
    scipy's quad when ``nodes`` is "quad"."""
    assert scene.temperature == 1.0
    M, m, inertia, n, alpha = 1.0, scene.mass_ratio, scene.inertia, scene.density, scene.restitution
    k3 = 2.0 * math.sqrt(2.0 / math.pi)

    def parts(lam):
        s2 = gamma_T / M + 1.0 / m + lam * lam * gamma_R / inertia
        s = np.sqrt(s2)
        c = (1 + alpha) / (1 / m + 1 / M + lam * lam / inertia)
        e_t = -c * (gamma_T / M) * k3 * s + c * c / (2 * M) * k3 * s ** 3
        e_r = -c * lam * lam * (gamma_R / inertia) * k3 * s + c * c * lam * lam / (2 * inertia) * k3 * s ** 3
        return e_t, e_r

    if nodes == "quad":
        opts = dict(epsabs=0.0, epsrel=1e-13, limit=200)
        dET = n * quad(lambda x: parts(x)[0], -0.5, 0.5, **opts)[0]
        dER = n * quad(lambda x: parts(x)[1], -0.5, 0.5, **opts)[0]
    else:
        x, w = _GL
        e_t, e_r = parts(0.5 * x)  # lambda on [-L/2, L/2]
        dET, dER = n * 0.5 * np.dot(w, e_t), n * 0.5 * np.dot(w, e_r)
    return float(dET), float(2.0 * dER)  # <E_T> = gamma_T T, <E_R> = gamma_R T / 2


_GL = np.polynomial.legendre.leggauss(60)


def test_relax_matches_independent_radau_integration():
    """theory.relax (LSODA at rtol 1e-11 on ``rates``, closed-form integrals) against an
    independent formulation integrated by a different method: the collision integral by
    adaptive quadrature over the needle (``collision_integral_rates``), Radau (implicit,
    order 5) at rtol 1e-12, along the whole curve, to 1e-9."""
    scene = Scene(0.3, 2.0, 1 / 16, density=2.0)
    times = np.linspace(0, 10, 21)
    rel = relax(scene, 2.0, 0.05, times)

    def rhs(_t, y):
        return np.array(collision_integral_rates(scene, max(y[0], 0.0), max(y[1], 0.0)))

    ref = solve_ivp(rhs, (0, 10), [2.0, 0.05], method="Radau", t_eval=times, rtol=1e-12, atol=1e-14)
    assert ref.success
    np.testing.assert_allclose(rel.gamma_T, ref.y[0], rtol=1e-9)
    np.testing.assert_allclose(rel.gamma_R, ref.y[1], rtol=1e-9)
    assert rel.gamma_T_err is None
    # the two formulations agree pointwise too, far from the stationary state, and the
    # Gauss-Legendre rule equals adaptive quadrature
    for g in [(2.0, 0.05), (0.3, 1.7), (1.0, 1.0)]:
        np.testing.assert_allclose(rates(scene, *g), collision_integral_rates(scene, *g), rtol=1e-10)
        np.testing.assert_allclose(collision_integral_rates(scene, *g, nodes="quad"),
                                   collision_integral_rates(scene, *g), rtol=1e-12)


def test_density_only_sets_the_time_scale():
    base = Scene(0.6, 0.5, 0.1, density=1.0)
    dense = Scene(0.6, 0.5, 0.1, density=4.0)
    t = np.linspace(0, 3, 7)
    a = relax(base, 0.2, 1.5, 4 * t)
    b = relax(dense, 0.2, 1.5, t)
    np.testing.assert_allclose(a.gamma_T, b.gamma_T, rtol=1e-9)
    np.testing.assert_allclose(a.gamma_R, b.gamma_R, rtol=1e-9)


def test_relax_from_stationary_state_stays():
    scene = Scene(0.4, 1.0, 1 / 12)
    r = solve(scene)
    rel = relax(scene, r.gamma_T, r.gamma_R, [0, 1, 10, 10, 100])
    np.testing.assert_allclose(rel.gamma_T, r.gamma_T, rtol=1e-11)
    np.testing.assert_allclose(rel.gamma_R, r.gamma_R, rtol=1e-11)


def test_elastic_relaxes_to_one_from_cold_rotation():
    scene = Scene(1.0, 1.0, 1 / 12)
    rel = relax(scene, 1.0, 0.0, np.linspace(0, 50, 6))
    assert rel.gamma_R[0] == 0.0 and np.all(np.diff(rel.gamma_R) > 0)
    assert rel.gamma_R[-1] == pytest.approx(1.0, rel=1e-8)


@pytest.mark.parametrize("kwargs", [dict(gamma_T0=0.0), dict(gamma_T0=np.nan), dict(gamma_R0=-1.0),
                                    dict(times=[1.0, 0.5]), dict(times=[-1.0]), dict(times=[]),
                                    dict(times=[[0.0, 1.0]]), dict(times=[0, np.inf]),
                                    dict(times="abc")])
def test_relax_rejects_bad_input(kwargs):
    args = dict(gamma_T0=1.0, gamma_R0=1.0, times=[0.0, 1.0]) | kwargs
    with pytest.raises(InputError):
        relax(Scene(0.5), **args)


def direct_collision_frequency(scene, gamma_T, gamma_R):
    """nu = int d lambda n E|g|, E|g| = int |g| phi_s(g) dg with s^2 = Var v_n + Var Y +
    lambda^2 Var omega straight from the ansatz (no s0, a, k or J1): a double quad."""
    T, m, I, n = scene.temperature, scene.mass_ratio, scene.inertia, scene.density

    def e_abs_g(lam):
        s = math.sqrt(gamma_T * T + T / m + lam**2 * gamma_R * T / I)
        return quad(lambda g: abs(g) * math.exp(-g * g / (2 * s * s)) / (s * math.sqrt(2 * math.pi)),
                    -np.inf, np.inf, points=None, epsabs=0, epsrel=1e-13, limit=200)[0]

    nu_phys = quad(lambda lam: n * e_abs_g(lam), -0.5, 0.5, epsabs=0, epsrel=1e-13)[0]
    return nu_phys * math.sqrt(1.0 / T)  # per reduced time unit L sqrt(M/T)


@pytest.mark.parametrize("scene,gammas", [(Scene(0.5, 1.0, 1 / 12), (0.52, 0.48)),
                                          (Scene(0.2, 1e-3, 1e-3, density=5.0, temperature=3.0), (2.0, 0.1)),
                                          (Scene(0.9, 50.0, 10.0, density=0.1), (0.3, 0.0))])
def test_collision_frequency_against_double_integral(scene, gammas):
    assert collision_frequency(scene, *gammas) == pytest.approx(direct_collision_frequency(scene, *gammas), rel=1e-10)


def test_collision_frequency_monte_carlo_and_record():
    scene = Scene(0.5, 1.0, 1 / 12, density=2.0)
    r = solve(scene)
    rng = np.random.default_rng(3)
    N = 1_000_000
    g = (rng.normal(0, math.sqrt(r.gamma_T), N) - rng.normal(0, 1.0, N)
         + rng.uniform(-0.5, 0.5, N) * rng.normal(0, math.sqrt(r.gamma_R / scene.inertia), N))
    w = scene.density * np.abs(g)
    assert abs(r.collision_frequency - w.mean()) <= 4 * w.std() / math.sqrt(N)  # k = 4
    assert r.to_dict()["collision_frequency"] == r.collision_frequency
    with pytest.raises(InputError):
        collision_frequency(scene, -1.0, 0.5)


@pytest.mark.parametrize("scene", [Scene(0.9, 100.0, 1 / 12), Scene(0.5, 1.0, 1 / 12), Scene(0.5, 0.01, 10.0)])
def test_relaxation_times_are_the_decay_of_the_integrated_odes(scene):
    """The slowest decay time is read off the integrated (nonlinear) relaxation at late
    times: log|gamma(t) - gamma_inf| falls with slope -1/tau_slow (independent of the
    finite-difference Jacobian behind relaxation_times)."""
    st = solve(scene)
    slow, fast = relaxation_times(scene)
    assert slow >= fast > 0
    t = np.array([8.0, 10.0]) * slow
    rel = relax(scene, 1.3 * st.gamma_T, 0.6 * st.gamma_R, t)
    dev = np.abs(rel.gamma_T - st.gamma_T) + np.abs(rel.gamma_R - st.gamma_R)
    measured = (t[1] - t[0]) / math.log(dev[0] / dev[1])
    assert measured == pytest.approx(slow, rel=2e-2)  # fast mode gone: exp(-8 slow/fast) tiny
    # the loss rate of gamma_T alone is not the decay time for a light needle
    if scene.mass_ratio == 100.0:
        gain_T, loss_T, _, _ = energy_balance(
            scene, st.gamma_T, st.gamma_R)
        assert slow * float(loss_T) > 10.0


def test_jacobian_against_a_coarser_difference():
    scene = Scene(0.7, 2.0, 0.05)
    st = solve(scene)
    j = jacobian(scene, st.gamma_T, st.gamma_R)
    h = 1e-4
    for col, e in enumerate(([h, 0.0], [0.0, h])):
        up = np.array(rates(scene, st.gamma_T + e[0], st.gamma_R + e[1]))
        dn = np.array(rates(scene, st.gamma_T - e[0], st.gamma_R - e[1]))
        assert np.allclose(j[:, col], (up - dn) / (2 * h), rtol=1e-6, atol=1e-10)


def test_relax_refuses_absurd_times_without_warnings():
    import warnings

    scene = Scene(0.9, 100.0, 1 / 12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning (overflow) would fail the test
        with pytest.raises(InputError, match="slowest relaxation times"):
            relax(scene, 1.0, 1.0, [0.0, 1e300])
        with pytest.raises(InputError, match="gamma_T0"):
            relax(scene, 1e300, 1.0, [0.0, 1.0])
        far = relax(scene, 1e6, 1e6, [0.0, 0.9e6 * relaxation_times(scene)[0]])
    st = solve(scene)
    assert far.gamma_T[-1] == pytest.approx(st.gamma_T, rel=1e-8)
