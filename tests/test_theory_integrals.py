"""Closed forms of the integrals of eqs (14)-(15) against adaptive quadrature.

The reference is ``scipy.integrate.quad`` (QUADPACK qags, epsrel 1.2e-14, the smallest it
accepts), with the integrands written out here from their definitions, and the points
x = 1/sqrt(k), 1/sqrt(ak) where the integrands change scale passed as breakpoints.
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from needlebath.theory.integrals import B_QUAD, K_SMALL, integrals
from needlebath.scene import InputError

NAMES = ("J1", "I1", "I2", "I3", "I4")


def quad_integrals(a, k):
    """J1, I1..I4 at (a, k) by adaptive quadrature of the defining integrands."""
    f = {
        "J1": lambda x: np.sqrt(1 + a * k * x * x),
        "I1": lambda x: np.sqrt(1 + a * k * x * x) / (1 + k * x * x),
        "I2": lambda x: (1 + a * k * x * x) ** 1.5 / (1 + k * x * x) ** 2,
        "I3": lambda x: x * x * np.sqrt(1 + a * k * x * x) / (1 + k * x * x),
        "I4": lambda x: x * x * (1 + a * k * x * x) ** 1.5 / (1 + k * x * x) ** 2,
    }
    points = [p for p in (k ** -0.5 if k > 0 else 2.0, (a * k) ** -0.5 if a * k > 0 else 2.0)
              if 0 < p < 1]
    out = []
    with warnings.catch_warnings():
        # QUADPACK warns that 1.2e-14 is at its roundoff limit; the value is still the best
        warnings.simplefilter("ignore")
        for name in NAMES:
            out.append(quad(f[name], 0.0, 1.0, epsabs=0.0, epsrel=1.2e-14, limit=500,
                            points=points or None)[0])
    return np.array(out)


A_GRID = [1e-3, 1e-2, 0.1, 0.3, 0.5, 0.9, 1 - 1e-6, 1 - 1e-8, 1 - 1e-12, 1.0, 1 + 1e-12,
          1 + 1e-8, 1 + 1e-6, 1.1, 2.0, 10.0, 100.0, 1e3]
K_GRID = [0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, 1e-2, 0.9 * K_SMALL, K_SMALL, 1.1 * K_SMALL,
          0.1, 0.5, 1.0, 1.5, 3.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6, 1e7]


def test_integrals_match_quadrature_on_grid():
    """1e-12 relative over a in [1e-3, 1e3] (incl. |a - 1| <= 1e-8, a = 1), k in {0} U [1e-12, 1e7]."""
    worst = 0.0
    for a in A_GRID:
        values = integrals(a, np.array(K_GRID))
        for j, k in enumerate(K_GRID):
            ref = quad_integrals(a, k)
            got = np.array([v[j] for v in values])
            err = np.max(np.abs(got - ref) / ref)
            worst = max(worst, err)
            assert err <= 1e-12, (a, k, dict(zip(NAMES, got - ref)))
    assert worst > 0.0  # the comparison really ran on non-identical numbers


def test_integrals_match_quadrature_random():
    """Log-uniform random (a, k), a third of them within 1e-10..1e-2 of a = 1."""
    rng = np.random.default_rng(20040101)
    a = 10 ** rng.uniform(-3, 3, 200)
    a[::3] = 1 + rng.choice([-1, 1], a[::3].size) * 10 ** rng.uniform(-10, -2, a[::3].size)
    k = 10 ** rng.uniform(-12, 7, 200)
    got = np.array(integrals(a, k))
    for i in range(a.size):
        ref = quad_integrals(a[i], k[i])
        assert np.max(np.abs(got[:, i] - ref) / ref) <= 1e-12, (a[i], k[i])


def test_closed_forms_beyond_quadrature_range_of_a_gt_1():
    """a > 1 with a k > B_QUAD uses the closed forms (cancellation-free I1)."""
    for a, k in [(2.0, 1e11), (1e3, 1e8), (2e3, 1e7), (1e5, 1e6)]:
        assert a * k > B_QUAD
        got = np.array(integrals(a, k))
        assert np.max(np.abs(got - quad_integrals(a, k)) / quad_integrals(a, k)) <= 1e-12


def test_exact_values():
    """k = 0: all integrands are 1 or x^2. a = 1: I1 = I2 = asinh(sqrt k)/sqrt k, I3 = I4."""
    v = integrals(0.7, 0.0)
    np.testing.assert_array_equal(np.array(v), [1, 1, 1, 1 / 3, 1 / 3])
    for k in [1e-6, 0.3, 7.0, 1e5]:
        v = integrals(1.0, k)
        exact = np.arcsinh(np.sqrt(k)) / np.sqrt(k)
        assert v.I1 == pytest.approx(exact, rel=1e-14)
        assert v.I2 == pytest.approx(exact, rel=1e-14)
        assert v.I3 == pytest.approx(float(v.I4), rel=1e-14)
        # J1 = int sqrt(1 + k x^2) = sqrt(1+k)/2 + asinh(sqrt k)/(2 sqrt k)
        assert v.J1 == pytest.approx(0.5 * np.sqrt(1 + k) + 0.5 * exact, rel=1e-14)


def test_continuous_across_branches():
    """No jump where the evaluation switches method (k = K_SMALL, a = 1, a k = 0.1)."""
    for a, ks in [(0.5, K_SMALL), (1e-3, K_SMALL), (1.0, K_SMALL)]:
        lo, hi = np.array(integrals(a, ks * (1 - 1e-13))), np.array(integrals(a, ks * (1 + 1e-13)))
        assert np.max(np.abs(lo - hi) / hi) <= 1e-13
    for k in [1e-3, 1.0, 1e4]:
        lo, hi = np.array(integrals(1 - 1e-15, k)), np.array(integrals(1 + 1e-15, k))
        assert np.max(np.abs(lo - hi) / hi) <= 1e-13
    lo, hi = np.array(integrals(10.0, 0.01 * (1 - 1e-13))), np.array(integrals(10.0, 0.01 * (1 + 1e-13)))
    assert np.max(np.abs(lo - hi) / hi) <= 1e-13


def test_broadcasting_and_bad_input():
    v = integrals(np.array([[0.2], [0.8]]), np.array([0.0, 0.01, 5.0]))
    assert v.I3.shape == (2, 3)
    assert v.I3[1, 2] == integrals(0.8, 5.0).I3
    for a, k in [(-0.1, 1.0), (0.5, -1.0), (np.nan, 1.0), (0.5, np.inf)]:
        with pytest.raises(InputError):
            integrals(a, k)


@pytest.mark.slow
def test_integrals_match_quadrature_random_many():
    """3000 random (a, k) (slow: ~3 s); measured worst 1.1e-14 with needlebath 0.1.0."""
    rng = np.random.default_rng(5)
    for i in range(3000):
        a, k = 10 ** rng.uniform(-3, 3), 10 ** rng.uniform(-12, 7)
        if i % 3 == 0:
            a = 1 + rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -2)
        ref = quad_integrals(a, k)
        assert np.max(np.abs(np.array(integrals(a, k)) - ref) / ref) <= 1e-12, (a, k)


def test_first_order_taylor_in_k():
    """k -> 0: sqrt(w)/u = 1 + (a/2 - 1) k x^2 + O(k^2), w^{3/2}/u^2 = 1 + (3a/2 - 2) k x^2
    + O(k^2), sqrt(w) = 1 + a k x^2/2 + O(k^2): the small-k branch against the series."""
    k = 1e-7
    for a in [0.0, 0.3, 1.0, 2.5]:
        v = integrals(a, k)
        tol = 10 * k * k * (1 + a) ** 2  # the O(k^2) remainder
        assert abs(v.J1 - (1 + a * k / 6)) <= tol
        assert abs(v.I1 - (1 + (a / 2 - 1) * k / 3)) <= tol
        assert abs(v.I2 - (1 + (1.5 * a - 2) * k / 3)) <= tol
        assert abs(v.I3 - (1 / 3 + (a / 2 - 1) * k / 5)) <= tol
        assert abs(v.I4 - (1 / 3 + (1.5 * a - 2) * k / 5)) <= tol
