"""Error analysis on synthetic series with known answers: AR(1) autocorrelation times,
blocking plateau, replica means."""

import math

import numpy as np
import pytest

from needlebath.stats import ar1_tau, blocking, blocking_plateau, replica_estimate, sokal_tau


def _ar1(phi, n, seed):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / math.sqrt(1 - phi * phi)
    for i in range(1, n):  # plain loop: n is small enough
        x[i] = phi * x[i - 1] + e[i]
    return x


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9, 0.98])
def test_sokal_and_blocking_recover_ar1_tau(phi):
    n = 400_000
    x = _ar1(phi, n, seed=int(phi * 100))
    tau = ar1_tau(phi)  # exact: (1 + phi) / (2 (1 - phi))
    t_sokal, window = sokal_tau(x)
    # Sokal: relative error ~ sqrt(2 (2W + 1) / n), plus the window's bias exp(-W/tau)
    assert abs(t_sokal - tau) <= 4 * tau * math.sqrt(2 * (2 * window + 1) / n) + 0.01 * tau  # k = 4
    vom, level, ok = blocking_plateau(blocking(x))
    assert ok
    t_block = n * vom / (2 * x.var())
    # blocking: the plateau estimate has relative error ~ sqrt(2 / n_blocks) at its level,
    # and approaches from below by ~ tau / block_size
    nb = n / 2 ** level
    assert abs(t_block - tau) <= 4 * tau * math.sqrt(2 / nb) + 2 * tau * tau / 2 ** level  # k = 4


def test_blocking_levels_of_white_noise_are_flat():
    x = np.random.default_rng(5).normal(size=2 ** 16)
    b = blocking(x)
    assert b["n_blocks"][0] == 2 ** 16 and b["block_size"][3] == 8
    expect = x.var() / (x.size - 1)
    assert b["var_of_mean"][0] == pytest.approx(expect, rel=1e-12)
    good = b["n_blocks"] >= 64
    assert np.all(np.abs(b["var_of_mean"][good] - 1 / x.size) <= 4 * b["var_of_mean_err"][good])  # k = 4


def test_replica_estimate_weighted_mean_and_error():
    e = replica_estimate([1.0, 2.0, 3.0, 4.0])
    assert e.value == 2.5
    assert e.error == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2, rel=1e-12)
    w = replica_estimate([1.0, 3.0], weights=[3.0, 1.0])
    assert w.value == pytest.approx(1.5)
    # R/(R-1) sum w^2 (x - mean)^2 = 2 (9/16 * 0.25 + 1/16 * 2.25)
    assert w.error == pytest.approx(math.sqrt(2 * (9 / 16 * 0.25 + 1 / 16 * 2.25)))
    assert math.isnan(replica_estimate([1.0]).error)


@pytest.mark.parametrize("seed", range(5))
def test_short_correlated_series_is_reported_unconverged(seed):
    # 5000 samples of an AR(1) with tau_int = 99.5: blocks long enough to be independent
    # leave a few dozen of them, so no trustworthy plateau exists. (The single-step rule
    # used before called all five seeds converged, at under 0.6 x the true variance.)
    phi = 0.99
    x = _ar1(phi, 5000, seed=seed)
    vom, level, ok = blocking_plateau(blocking(x))
    assert not ok
    # and the value it returns is the underestimate the flag warns about
    assert vom < 2 * ar1_tau(phi) * x.var() / x.size


def test_long_series_converges_with_enough_plateau_blocks():
    x = _ar1(0.5, 200_000, seed=11)
    vom, level, ok = blocking_plateau(blocking(x))
    assert ok and x.size / 2 ** level >= 200
