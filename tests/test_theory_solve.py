"""Stationary Gaussian theory (eqs 14-17): exact limits, invariants, independent reference."""

import warnings

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import needlebath
from needlebath import theory
from needlebath import InputError, Scene
from needlebath.theory import solve, solve_grid


def brute_force(alpha, m, inertia, M=1.0, L=1.0):
    """Eqs (14)-(17) by adaptive quadrature of the integrands as printed in the paper and
    scipy's brentq, sharing no code with ``theory`` (no closed forms, no Illinois)."""
    k = L * L / (4 * inertia * (1 / m + 1 / M))
    beta = (1 + alpha) / 2

    def q(f):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # QUADPACK's roundoff note at epsrel 1.2e-14
            return quad(f, 0, 1, epsabs=0, epsrel=1.2e-14, limit=500,
                        points=[k ** -0.5] if k > 1 else None)[0]

    def eq15(a):
        return (q(lambda x: a * x * x * np.sqrt(1 + a * k * x * x) / (1 + k * x * x))
                - beta * q(lambda x: x * x * (1 + a * k * x * x) ** 1.5 / (1 + k * x * x) ** 2))

    a = 1.0 if alpha == 1 else brentq(eq15, 1e-300, 1.0, xtol=1e-300, rtol=1e-15)
    b = beta * (q(lambda x: (1 + a * k * x * x) ** 1.5 / (1 + k * x * x) ** 2)
                / q(lambda x: np.sqrt(1 + a * k * x * x) / (1 + k * x * x)))
    gamma_T = b * M / (M + m * (1 - b))
    gamma_R = a * (M + m * gamma_T) / (M + m)
    return gamma_T, gamma_R, a, b, k


#: Reference values, produced by ``brute_force`` above (quad epsrel 1.2e-14 + brentq
#: rtol 1e-15; needlebath 0.1.0, scipy 1.17.1, numpy), printed with %.15g. Scene:
#: (alpha, m/M, I/(M L^2)) -> (gamma_T, gamma_R, a, b). The first is the paper's Fig. 2
#: scene (homogeneous needle, M = m), the second Fig. 3 (I = 1/16).
REFERENCE = {
    (0.5, 1.0, 1 / 12): (0.518953617780095, 0.480019244382603, 0.63203937074015, 0.683304100540647),
    (0.5, 1.0, 1 / 16): (0.501457401033927, 0.454486634531671, 0.605393978169083, 0.667960876796925),
    (0.9, 1.0, 1 / 12): (0.86931648525022, 0.855551390782795, 0.915362805103892, 0.930090214374648),
    (0.0, 1.0, 1 / 12): (0.270209637035054, 0.232288972141485, 0.365749031291714, 0.425456757934512),
    (0.5, 5.0, 1 / 12): (0.240003255286619, 0.213483700567308, 0.582223966761095, 0.654549489994878),
    (0.5, 0.2, 1 / 12): (0.684806471228239, 0.664531594822378, 0.701376482931143, 0.722775497840596),
}


@pytest.mark.parametrize("scene", list(REFERENCE))
def test_recorded_reference_values(scene):
    r = solve(Scene(*scene))
    for got, ref in zip((r.gamma_T, r.gamma_R, r.a, r.b), REFERENCE[scene]):
        assert got == pytest.approx(ref, rel=1e-12)


BRUTE_SCENES = [
    (0.0, 1e-6, 1e-4), (0.0, 1e6, 1e3), (0.3, 1e-3, 1e-2), (0.7, 1e3, 1e-4), (0.99, 1.0, 1 / 12),
    (0.5, 1e6, 1e-4), (0.1, 1e-6, 1e3), (0.8, 10.0, 1.0), (0.25, 0.05, 0.3), (0.6, 3.0, 1e2),
    (1.0, 2.0, 0.5), (0.95, 1e5, 1e-3),
]


@pytest.mark.parametrize("scene", BRUTE_SCENES)
def test_solve_matches_independent_brute_force(scene):
    """1e-10 relative to an independent quad + brentq solution of eqs (14)-(15)."""
    r = solve(Scene(*scene))
    ref = brute_force(*scene)
    for got, want in zip((r.gamma_T, r.gamma_R, r.a, r.b, r.k), ref):
        assert got == pytest.approx(want, rel=1e-10)


def test_result_satisfies_eqs_16_17_forward():
    for scene in BRUTE_SCENES:
        r = solve(Scene(*scene))
        m = scene[1]
        assert r.a == pytest.approx(r.gamma_R * (1 + m) / (1 + m * r.gamma_T), rel=1e-13)
        assert r.b == pytest.approx(r.gamma_T * (1 + m) / (1 + m * r.gamma_T), rel=1e-13)


def test_elastic_is_equipartition():
    for m, inertia in [(1.0, 1 / 12), (1e-6, 1e-4), (1e6, 1e3), (3.0, 1e-4)]:
        r = solve(Scene(1.0, m, inertia))
        assert (r.gamma_T, r.gamma_R, r.a, r.b) == (1.0, 1.0, 1.0, 1.0)
        g = solve_grid(1.0, m, inertia)
        assert g["gamma_T"] == 1.0 and g["gamma_R"] == 1.0


@pytest.mark.parametrize("m, inertia", [(1.0, 1 / 12), (1e-3, 1e-2), (30.0, 1 / 16), (3.0, 1e2)])
def test_nearly_elastic_approaches_equipartition_linearly(m, inertia):
    """alpha = 1 is hard-coded in solve (a = b = 1); the root-finding branch must meet it.
    At alpha = 1 - eps the deficits 1 - gamma agree with the independent brute force
    (rel 1e-5 of the deficit at eps = 1e-5) and are linear in eps: the slopes at eps =
    1e-5 and 1e-8 agree to 1e-3 (the relative curvature is O(eps): 3e-3 between 1e-4 and
    1e-7 at m/M = 30) and are positive (gamma < 1 for alpha < 1)."""
    slopes = {}
    for eps in (1e-5, 1e-8):
        r = solve(Scene(1.0 - eps, m, inertia))
        g = solve_grid(1.0 - eps, m, inertia)
        slopes[eps] = ((1 - r.gamma_T) / eps, (1 - r.gamma_R) / eps)
        assert g["gamma_T"] == pytest.approx(r.gamma_T, rel=1e-12)
        if eps == 1e-5:
            ref = brute_force(1.0 - eps, m, inertia)
            assert 1 - r.gamma_T == pytest.approx(1 - ref[0], rel=1e-5)
            assert 1 - r.gamma_R == pytest.approx(1 - ref[1], rel=1e-5)
    for q in range(2):
        assert slopes[1e-8][q] == pytest.approx(slopes[1e-5][q], rel=1e-3)
        assert slopes[1e-8][q] > 0.1


def test_light_bath_limit():
    """m/M -> 0: gamma_T = gamma_R = (1 + alpha)/2 (eq 18), corrections O(m/M) and O(k)."""
    for alpha in [0.0, 0.4, 0.9]:
        for inertia in [1 / 12, 1e-2]:
            m = 1e-7
            r = solve(Scene(alpha, m, inertia))
            eps = 10 * max(m, r.k)  # first-order corrections in m/M and k
            assert abs(r.gamma_T - (1 + alpha) / 2) <= eps
            assert abs(r.gamma_R - (1 + alpha) / 2) <= eps


def test_disk_tracer_limit():
    """k -> 0 at fixed m/M (I -> inf): the needle is a disk tracer (Martin & Piasecki 1999).

    At k = 0 every integral is elementary (I1 = I2 = 1, I3 = I4 = 1/3), so eq (15) gives
    a = (1+alpha)/2 and eq (14) b = (1+alpha)/2; eq (17) inverted then gives
    gamma_T = b M/(M + m (1 - b)) = (1+alpha) M/(2M + (1-alpha) m), and eq (16)
    gamma_R = a (M + m gamma_T)/(M + m). Corrections are O(k).
    """
    for alpha in [0.0, 0.5, 0.8]:
        for m in [0.1, 1.0, 30.0]:
            inertia = 1e9
            r = solve(Scene(alpha, m, inertia))
            mp = (1 + alpha) / (2 + (1 - alpha) * m)
            assert r.k < 1e-9
            assert r.gamma_T == pytest.approx(mp, rel=10 * r.k, abs=0)
            beta = (1 + alpha) / 2
            assert r.gamma_R == pytest.approx(beta * (1 + m * mp) / (1 + m), rel=10 * r.k, abs=0)


@pytest.mark.parametrize("alpha, m", [(0.0, 1.0), (0.5, 0.1), (0.8, 30.0)])
def test_disk_tracer_limit_is_approached_at_first_order(alpha, m):
    """The O(k) correction to the disk tracer is really there and linear: the coefficient
    c(k) = (gamma_T(k) - gamma_disk)/k is the same at k = 1e-4 and 1e-5 (to 1e-2, the O(k)
    relative curvature), non-zero, and matches the brute force at k = 1e-3 (a solve that
    ignored k, or reduced every scene with small k to the disk, would give c = 0)."""
    mp = (1 + alpha) / (2 + (1 - alpha) * m)
    c = {}
    for k in (1e-3, 1e-4, 1e-5):
        inertia = 1.0 / (4 * k * (1 / m + 1))
        r = solve(Scene(alpha, m, inertia))
        assert r.k == pytest.approx(k, rel=1e-14)
        c[k] = (r.gamma_T - mp) / k
        if k == 1e-3:
            ref = brute_force(alpha, m, inertia)
            assert c[k] == pytest.approx((ref[0] - mp) / k, rel=1e-6)
    assert abs(c[1e-4]) > 1e-3
    assert c[1e-5] == pytest.approx(c[1e-4], rel=1e-2)


def random_scenes(n, seed=2004):
    rng = np.random.default_rng(seed)
    return (rng.uniform(0, 1, n), 10 ** rng.uniform(-6, 6, n), 10 ** rng.uniform(-4, 3, n))


def test_grid_equals_scalar_solve():
    """solve_grid (the compiled kernels looped over a grid) against solve, scene by scene, to 1e-12."""
    alpha, m, inertia = random_scenes(300)
    alpha[:5] = [0.0, 1.0, 1.0, 0.0, 0.5]
    g = solve_grid(alpha, m, inertia)
    worst = 0.0
    for i in range(alpha.size):
        r = solve(Scene(alpha[i], m[i], inertia[i]))
        for key in ("gamma_T", "gamma_R", "a", "b", "k"):
            err = abs(g[key][i] - getattr(r, key)) / abs(getattr(r, key))
            worst = max(worst, err)
            assert err <= 1e-12, (key, alpha[i], m[i], inertia[i])


def test_a_few_scenes_take_the_scalar_kernel_and_agree_with_the_grid_kernel():
    """solve_grid on up to _FEW_SCENES scenes (solve's scalar kernel, one by one) against the
    vectorised kernel on the same scenes inside a larger grid, to 1e-12."""
    from needlebath.theory import gaussian
    alpha, m, inertia = random_scenes(64, seed=5)
    whole = solve_grid(alpha, m, inertia)
    n = gaussian._FEW_SCENES
    for j in range(0, 64, n):
        part = solve_grid(alpha[j:j + n], m[j:j + n], inertia[j:j + n])
        for key in ("gamma_T", "gamma_R", "a", "b"):
            assert np.allclose(part[key], whole[key][j:j + n], rtol=1e-12, atol=0), key
    one = solve_grid(0.5, 2.0, 0.1)
    assert one["gamma_T"].shape == () and float(one["gamma_T"]) == solve(Scene(0.5, 2.0, 0.1)).gamma_T


def test_physical_invariants_random_scenes():
    """0 < gamma <= 1; gamma_T > gamma_R for alpha < 1; monotone increasing in alpha;
    the gap gamma_T - gamma_R shrinks as the inertia grows."""
    alpha, m, inertia = random_scenes(400, seed=7)
    alpha = np.minimum(alpha, 0.999)
    g = solve_grid(alpha, m, inertia)
    assert np.all((g["gamma_T"] > 0) & (g["gamma_T"] <= 1))
    assert np.all((g["gamma_R"] > 0) & (g["gamma_R"] <= 1))
    assert np.all(g["gamma_T"] > g["gamma_R"])
    # monotone in alpha at each (m, I): 41 alphas per scene
    alphas = np.linspace(0, 1, 41)[:, None]
    ga = solve_grid(alphas, m[None, :50], inertia[None, :50])
    assert np.all(np.diff(ga["gamma_T"], axis=0) > 0)
    assert np.all(np.diff(ga["gamma_R"], axis=0) > 0)
    # gap shrinking with inertia at each (alpha, m): 30 inertias from 1e-4 to 1e3. It holds
    # for alpha <= 0.92 at every m/M and for m/M <= 40 at every alpha (dense scans, 0.1.0);
    # see test_gap_not_monotone_in_inertia_for_heavy_bath_nearly_elastic for the exception.
    inertias = np.geomspace(1e-4, 1e3, 30)[:, None]
    pick = alpha[:80] <= 0.9
    gi = solve_grid(alpha[None, :80][:, pick], m[None, :80][:, pick], inertias)
    gap = gi["gamma_T"] - gi["gamma_R"]
    assert np.all(np.diff(gap, axis=0) < 0)
    pick = m[:80] <= 30
    gi = solve_grid(np.array([[0.95, 0.99, 0.999]])[:, :, None], m[None, None, :80][:, :, pick],
                    inertias[:, :, None])
    assert np.all(np.diff(gi["gamma_T"] - gi["gamma_R"], axis=0) < 0)


def test_gap_not_monotone_in_inertia_for_heavy_bath_nearly_elastic():
    """Eqs (14)-(15) themselves (independent brute force) give a gap gamma_T - gamma_R
    that first GROWS with I for m/M >~ 40 and alpha >~ 0.93: it is not a solver artefact."""
    lo = brute_force(0.99, 1e4, 1e-4)
    hi = brute_force(0.99, 1e4, 1e-2)
    assert hi[0] - hi[1] > 1.1 * (lo[0] - lo[1])
    g = solve_grid(0.99, 1e4, np.array([1e-4, 1e-2]))
    np.testing.assert_allclose(g["gamma_T"] - g["gamma_R"], [lo[0] - lo[1], hi[0] - hi[1]], rtol=1e-8)


def test_grid_broadcasting_and_shapes():
    g = solve_grid(np.linspace(0, 1, 5)[:, None], np.array([0.5, 1.0, 2.0]), 1 / 12)
    assert g["gamma_T"].shape == (5, 3)
    r = solve(Scene(0.25, 2.0, 1 / 12))
    assert g["gamma_T"][1, 2] == pytest.approx(r.gamma_T, rel=1e-13)
    g0 = solve_grid(0.5, 1.0, 1 / 12)
    assert g0["gamma_T"].shape == ()


@pytest.mark.parametrize("args", [(1.5, 1, 1), (-0.1, 1, 1), (np.nan, 1, 1), (0.5, -1, 1),
                                  (0.5, 0, 1), (0.5, 1, 0), (0.5, 1, np.inf), ([], 1, 1)])
def test_grid_rejects_bad_input(args):
    with pytest.raises(InputError):
        solve_grid(*args)


def test_solve_rejects_non_scene():
    with pytest.raises(InputError):
        solve(0.5)


def test_result_record():
    r = solve(Scene(0.5, 1.0, 1 / 12, density=2.0))
    d = r.to_dict()
    assert d["method"] == "theory" and d["seed"] is None
    assert d["gamma_T"] == r.gamma_T and d["gamma_T_err"] == 0.0
    assert d["a"] == r.a and d["b"] == r.b and d["k"] == r.k
    assert d["scene"]["density"] == 2.0
    assert d["wall_seconds"] >= 0 and d["version"] == needlebath.VERSION
    with pytest.raises(Exception):
        r.gamma_T = 0.0  # frozen


def test_solve_matches_brute_force_on_random_scenes():
    """200 random scenes over alpha in [0, 1], m/M in [1e-6, 1e6], I in [1e-4, 1e3]: 1e-10."""
    alpha, m, inertia = random_scenes(200, seed=99)
    for i in range(alpha.size):
        r = solve(Scene(alpha[i], m[i], inertia[i]))
        ref = brute_force(alpha[i], m[i], inertia[i])
        for got, want in zip((r.gamma_T, r.gamma_R, r.a, r.b), ref):
            assert got == pytest.approx(want, rel=1e-10), (alpha[i], m[i], inertia[i])


def test_eq15_root_is_unique():
    """h(a) = a I3/I4 rises strictly from h(0) = 0 to h(1) = 1 (checked on a grid), so
    eq (15), h(a) = (1 + alpha)/2, has exactly one root in [0, 1] for every alpha."""
    from needlebath.theory.integrals import integrals

    a = np.linspace(0, 1, 1001)[:, None]
    k = np.geomspace(1e-10, 1e7, 120)[None, :]
    v = integrals(a, k)
    h = a * v.I3 / v.I4
    assert np.all(np.diff(h, axis=0) > 0)
    np.testing.assert_allclose(h[-1], 1.0, rtol=1e-14)


# The compiled scalar path (theory._kernels) against the plain route it replaces: the
# integral arrays of theory.integrals and scipy's brentq (gaussian._solve_reference).

#: alpha in [0, 1] with 1 and 1 - 1e-9 (a near 1), m/M in [1e-3, 1e3], I in [1e-3, 10];
#: k runs from 2.5e-5 to 250 across K_SMALL = 0.05, the Gauss-closed-form switch.
FAST_ALPHAS = (0.0, 0.1, 0.5, 0.9, 0.999, 1.0 - 1e-9, 1.0)
FAST_MASSES = (1e-3, 0.03, 1.0, 30.0, 1e3)
FAST_INERTIAS = (1e-3, 1e-2, 1 / 12, 1.0, 10.0)
#: k at and around the branch switch K_SMALL (0.05), the disk limit (k -> 0) and large k
#: (I -> 0 at m/M = 1e3 gives k up to the validated K_MAX = 1e7).
FAST_K = (0.0, 1e-12, 1e-6, 0.05 * (1 - 1e-12), 0.05, 0.05 * (1 + 1e-12), 1e3, 1e5, 1e7)


def _inertia_of_k(k, m):
    return 1.0 / (4.0 * k * (1.0 / m + 1.0))


def _fast_scenes():
    for alpha in FAST_ALPHAS:
        for m in FAST_MASSES:
            for inertia in FAST_INERTIAS:
                yield alpha, m, inertia
        for k in FAST_K[1:]:
            yield alpha, 1.0, _inertia_of_k(k, 1.0)
            yield alpha, 1e3, _inertia_of_k(k, 1e3)


def test_fast_solve_matches_reference_route():
    """solve (compiled kernels) against _solve_reference (integral arrays + brentq): 1e-12
    relative in gamma_T, gamma_R, a, b over the grid, branch points included."""
    from needlebath.theory.gaussian import _solve_reference

    for alpha, m, inertia in _fast_scenes():
        r = solve(Scene(alpha, m, inertia))
        a, b, gamma_T, gamma_R, k = _solve_reference(alpha, m, inertia)
        assert r.k == k
        for got, want in zip((r.gamma_T, r.gamma_R, r.a, r.b), (gamma_T, gamma_R, a, b)):
            assert got == pytest.approx(want, rel=1e-12, abs=0), (alpha, m, inertia)


def test_fast_grid_matches_reference_route():
    """solve_grid on the same grid, in one call, against the reference route: 1e-12."""
    from needlebath.theory.gaussian import _solve_reference

    scenes = np.array(list(_fast_scenes()))
    g = solve_grid(scenes[:, 0], scenes[:, 1], scenes[:, 2], density=2.0)
    for i, (alpha, m, inertia) in enumerate(scenes):
        want = _solve_reference(alpha, m, inertia)
        got = [g[key][i] for key in ("a", "b", "gamma_T", "gamma_R")]
        np.testing.assert_allclose(got, want[:4], rtol=1e-12, atol=0)
        nu = theory.collision_frequency(Scene(alpha, m, inertia, density=2.0), want[2], want[3])
        assert g["collision_frequency"][i] == pytest.approx(nu, rel=1e-12)


def test_fast_integrals_match_arrays():
    """The scalar integrals kernel against theory.integrals over every branch (k = 0,
    Gauss in x, Gauss in theta for a > 1, closed forms, a near 1, large k): 1e-13."""
    from needlebath.theory import _kernels
    from needlebath.theory.integrals import integrals

    for a in (0.0, 1e-3, 0.3, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 2.0, 1e3):
        for k in FAST_K + (0.1, 1.0, 1e4 / a if a else 1e4, 1e11 / max(a, 1.0)):
            want = integrals(a, k)
            got = _kernels.integrals(a, k)
            np.testing.assert_allclose(got, [float(v) for v in want], rtol=1e-13, atol=0,
                                       err_msg=f"a = {a}, k = {k}")


def test_fast_solve_exact_limits():
    """alpha = 1: gamma_T = gamma_R = 1; m/M -> 0: (1 + alpha)/2; k = 0 (exactly, by an
    infinite inertia): the disk tracer gamma_T = (1 + alpha) M/(2 M + (1 - alpha) m)."""
    from needlebath.theory import _kernels

    for m, inertia in [(1e-3, 1e-3), (1.0, 1 / 12), (1e3, 10.0)]:
        r = solve(Scene(1.0, m, inertia))
        assert (r.gamma_T, r.gamma_R) == (1.0, 1.0)
    for alpha in (0.0, 0.5, 0.9):
        beta = (1 + alpha) / 2
        r = solve(Scene(alpha, 1e-12, 1 / 12))
        assert r.gamma_T == pytest.approx(beta, rel=1e-10)
        assert r.gamma_R == pytest.approx(beta, rel=1e-10)
        for m in (1e-3, 1.0, 1e3):
            a, b, gamma_T, gamma_R, _, ok = _kernels.solve_scene(alpha, m, 0.0)
            assert ok
            assert gamma_T == pytest.approx((1 + alpha) / (2 + (1 - alpha) * m), rel=1e-14)
            assert a == pytest.approx(beta, rel=1e-14) and b == pytest.approx(beta, rel=1e-14)
            g = solve_grid(alpha, m, 1e300)  # k ~ 1e-300
            assert g["gamma_T"] == pytest.approx((1 + alpha) / (2 + (1 - alpha) * m), rel=1e-14)


def test_fast_solve_provenance():
    r = solve(Scene(0.5, 1.0, 1 / 12))
    assert dict(r.provenance.parameters) == {"root_finder": "brent"}
    assert r.cost.cpu_seconds >= 0 and r.cost.wall_seconds >= 0
