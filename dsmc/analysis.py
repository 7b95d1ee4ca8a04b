"""Error analysis for correlated time series: replica means, Flyvbjerg-Petersen blocking,
Sokal's automatic windowing of the integrated autocorrelation time.

Conventions: for a stationary series x_1..x_N with autocorrelation rho(k), the integrated
autocorrelation time (in samples) is tau_int = 1/2 + sum_{k>=1} rho(k) (Sokal 1997), so that
Var(mean) = 2 tau_int Var(x) / N; tau_int = 1/2 for uncorrelated samples. For a continuous
process sampled as a time average over a run of length T_run, the integrated time in time
units is tau = int_0^inf rho(t) dt and Var(time average) = 2 tau Var(x) / T_run.

References: H. Flyvbjerg & H. G. Petersen, J. Chem. Phys. 91, 461 (1989); A. D. Sokal,
"Monte Carlo methods in statistical mechanics" (Cargese lectures, 1996), sec. 3.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath.result import Estimate

__all__ = ["replica_estimate", "blocking", "blocking_from_levels", "blocking_plateau",
           "sokal_tau", "ar1_tau"]


def replica_estimate(values, weights=None) -> Estimate:
    """Weighted mean of independent replica estimates and its standard error.

    Parameters
    ----------
    values : array_like, shape (R,)
        One estimate per replica (e.g. a time average).
    weights : array_like, shape (R,), optional
        Replica weights, e.g. each replica's simulated time (its time average then has
        variance ~ 1/weight). Default equal weights.

    Returns
    -------
    Estimate
        sum w_i x_i / sum w_i and sqrt(R/(R-1) sum w_i^2 (x_i - mean)^2) / sum w_i
        (the usual ratio-estimator error; for equal weights std(ddof=1)/sqrt(R)).
        With one replica the error is NaN (no spread to estimate it from).
    """
    x = np.asarray(values, dtype=float)
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    mean = float(np.sum(w * x))
    r = x.size
    if r < 2:
        return Estimate(mean, math.nan)
    var = r / (r - 1) * float(np.sum(w * w * (x - mean) ** 2))
    return Estimate(mean, math.sqrt(var))


def blocking(series) -> dict:
    """Flyvbjerg-Petersen blocking of a series (plain numpy reference).

    Returns a dict of arrays over blocking levels (level 0 = the series itself):
    ``block_size`` (samples per block), ``n_blocks``, ``var_of_mean`` (the estimate
    Var(block means)/(n_blocks - 1) of the variance of the mean) and ``var_of_mean_err``
    (its standard error, var_of_mean * sqrt(2/(n_blocks - 1))).
    """
    x = np.asarray(series, dtype=float)
    sizes, counts, sums, sumsqs = [], [], [], []
    size = 1
    while x.size >= 2:
        sizes.append(size)
        counts.append(x.size)
        sums.append(x.sum())
        sumsqs.append(np.dot(x, x))
        x = 0.5 * (x[: x.size // 2 * 2: 2] + x[1: x.size // 2 * 2: 2])
        size *= 2
    return _levels(np.array(sizes, float), np.array(counts, float), np.array(sums),
                   np.array(sumsqs))


def blocking_from_levels(levels) -> dict:
    """:func:`blocking` from the kernel's online accumulator (shape (nlevels, >=3):
    sum, sum of squares, count per level, level k holding means of 2^k bins)."""
    lv = np.asarray(levels, dtype=float)
    keep = lv[:, 2] >= 2
    k = np.nonzero(keep)[0]
    return _levels(2.0 ** k, lv[k, 2], lv[k, 0], lv[k, 1])


def _levels(sizes, counts, sums, sumsqs) -> dict:
    mean = sums / counts
    var = np.maximum(sumsqs / counts - mean ** 2, 0.0)  # biased variance of block means
    vom = var / (counts - 1)
    return {"block_size": sizes, "n_blocks": counts, "var_of_mean": vom,
            "var_of_mean_err": vom * np.sqrt(2.0 / (counts - 1))}


def blocking_plateau(levels: dict, min_blocks: int = 32, plateau_blocks: int = 200) -> tuple[float, int, bool]:
    """Variance of the mean read off the blocking plateau.

    The blocked estimate grows with the block size until blocks are longer than the
    correlation time, then stays flat within its error. The plateau starts at the first
    level j + 1 such that the next two steps (j -> j+1 and j+1 -> j+2) both rise by at most
    two error bars (one flat step is often a fluctuation on the way up); the value is the
    larger of levels j and j + 1, since the approach is from below. Only levels with at
    least ``min_blocks`` blocks are used.

    Returns
    -------
    (var_of_mean, level, converged)
        ``converged`` is False when no plateau was found or when it holds fewer than
        ``plateau_blocks`` blocks (its own error, sqrt(2/n_blocks), would be > 10 % and a
        slow mode can hide behind it): the run is too short for its correlation time and
        the value is an underestimate (the largest usable level without a plateau).
    """
    vom = levels["var_of_mean"]
    err = levels["var_of_mean_err"]
    nb = levels["n_blocks"]
    usable = np.nonzero(nb >= min_blocks)[0]
    if usable.size == 0:
        return math.nan, -1, False
    for j in usable[:-2]:
        if vom[j + 1] - vom[j] <= 2.0 * err[j + 1] and vom[j + 2] - vom[j + 1] <= 2.0 * err[j + 2]:
            return float(max(vom[j], vom[j + 1])), int(j + 1), bool(nb[j + 1] >= plateau_blocks)
    j = int(usable[-1])
    return float(vom[j]), j, False


def sokal_tau(series, c: float = 5.0) -> tuple[float, int]:
    """Integrated autocorrelation time with Sokal's automatic window.

    tau(W) = 1/2 + sum_{k=1}^{W} rho(k); the window is the smallest W with W >= c tau(W).

    Returns
    -------
    (tau_int, window) in units of the sampling interval.
    """
    x = np.asarray(series, dtype=float)
    n = x.size
    if n < 4:
        raise ValueError("sokal_tau needs at least 4 samples")
    x = x - x.mean()
    size = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(x, size)
    acf = np.fft.irfft(f * np.conj(f), size)[:n]
    if acf[0] == 0.0:
        return 0.5, 0
    rho = acf / acf[0]
    taus = np.cumsum(rho) - 0.5  # tau(W) = 1/2 + sum_{1..W} rho
    w = np.arange(n)
    ok = np.nonzero(w >= c * taus)[0]
    window = int(ok[0]) if ok.size else n - 1
    return float(taus[window]), window


def ar1_tau(phi: float) -> float:
    """Exact tau_int of an AR(1) series x_t = phi x_{t-1} + noise: (1 + phi) / (2 (1 - phi))."""
    return (1.0 + phi) / (2.0 * (1.0 - phi))
