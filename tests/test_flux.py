"""The equilibrium flux into the needle's disk (needlebath._flux): the table against its
exact limits and against Monte Carlo averages over the Maxwellian."""

import math

import numpy as np
import pytest

from needlebath import _flux as F


def test_limits_and_asymptotics():
    f1, f2 = F.flux_integrals([0.0])
    assert f1[0] == pytest.approx(math.sqrt(math.pi / 2), rel=1e-12)  # E|u| of a 2-D Maxwellian / sd
    assert f2[0] == pytest.approx(3 * math.sqrt(math.pi / 2), rel=1e-12)  # E|u|^3 / sd^3
    s = np.array([20.0, 40.0, 59.0])
    f1, f2 = F.flux_integrals(s)
    assert np.allclose((f1 - s) * s, 0.5, atol=2e-3) and np.allclose((f2 - 2 * s) * s, 2.0, atol=5e-3)
    for x in (60.0, 80.0):  # beyond the table: the asymptotic forms, continuous at its end
        a = F.flux_moments(x)
        b = F.flux_integrals([x])
        assert a[0] == pytest.approx(b[0][0], rel=1e-7) and a[1] == pytest.approx(b[1][0], rel=1e-7)


def test_table_interpolation_against_the_quadrature():
    s = np.linspace(0.0, 59.9, 2001) + 0.0037
    f1, f2 = F.flux_integrals(s)
    got = np.array([F.flux_moments(x) for x in s]).T
    assert np.max(np.abs(got[0] / f1 - 1)) < 1e-5 and np.max(np.abs(got[1] / f2 - 1)) < 1e-5


@pytest.mark.parametrize("s", [0.3, 1.0, 2.5, 7.0])
def test_against_monte_carlo_over_the_maxwellian(s):
    rng = np.random.default_rng(int(10 * s))
    u = rng.normal(size=(2_000_000, 2))
    a = np.hypot(u[:, 0] - s, u[:, 1])
    b = a * (u * u).sum(1)
    f1, f2 = F.flux_moments(s)
    k = 4.0  # error bars of the Monte Carlo means
    assert abs(f1 - a.mean()) < k * a.std() / math.sqrt(a.size)
    assert abs(f2 - b.mean()) < k * b.std() / math.sqrt(b.size)
