"""The statistics every simulated rung shares: replica means, Flyvbjerg-Petersen blocking
(of a series and of a ratio), the one rule that picks the reported error bar, Sokal's
automatic windowing of the integrated autocorrelation time, and the reduction of sampled
histograms over replicas.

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

from needlebath.result import Estimate, Histogram

__all__ = ["replica_estimate", "blocking", "blocking_from_levels", "blocking_plateau", "ratio_blocking_error",
           "pooled_error", "choose_error_bar", "histogram", "sokal_tau", "ar1_tau", "FEW_REPLICAS",
           "ERROR_DISAGREEMENT"]

#: Below this many replicas the replica spread is a poor error estimate (for R = 4 the
#: replica standard error has 3 degrees of freedom and under-covers); the error bar is then
#: the larger of it and the pooled blocking error.
FEW_REPLICAS = 10
#: Replica and blocking errors differing by more than this factor raise a warning.
ERROR_DISAGREEMENT = 2.0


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

    Parameters
    ----------
    series : array_like
        A stationary series, shape (n,).

    Returns
    -------
    dict
        The arrays over blocking levels named above.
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
    sum, sum of squares, count per level, level k holding means of 2^k bins).

    Parameters
    ----------
    levels : array_like
        The accumulator, shape (nlevels, >= 3).

    Returns
    -------
    dict
        As :func:`blocking`.
    """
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

    Parameters
    ----------
    levels : dict
        Blocking levels, as :func:`blocking` returns them.
    min_blocks : int
        Fewest blocks a level may have to be read.
    plateau_blocks : int
        Blocks a level needs for the plateau to count as converged.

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

    Parameters
    ----------
    series : array_like
        A stationary series, shape (n,).
    c : float
        Sokal's window constant: the window is the first W >= c tau_int(W).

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
    """Exact tau_int of an AR(1) series x_t = phi x_{t-1} + noise: (1 + phi) / (2 (1 - phi)).

    Parameters
    ----------
    phi : float
        The AR(1) coefficient, abs(phi) < 1.

    Returns
    -------
    float
        tau_int in units of the sampling interval.
    """
    return (1.0 + phi) / (2.0 * (1.0 - phi))


def ratio_blocking_error(a, t, min_blocks: int = 32) -> tuple[float, int, bool]:
    """Blocking standard error of a ratio r = sum(a) / sum(t) of one replica's series.

    ``a`` and ``t`` are the increments of the numerator and denominator over consecutive
    stretches of one run (e.g. the integral of v^2 and the duration of each stretch). To
    first order r has the variance of the mean of z_k = (a_k - r t_k) / mean(t), which
    Flyvbjerg-Petersen blocking (:func:`blocking`, read off by :func:`blocking_plateau`)
    estimates with the stretches' correlations.

    Parameters
    ----------
    a : array_like
        Increments of the numerator, shape (n,).
    t : array_like
        Increments of the denominator (e.g. durations in L sqrt(M/T)), shape (n,).
    min_blocks : int
        Fewest blocks a level may have to be read.

    Returns
    -------
    (error, degrees_of_freedom, converged)
        NaN error when the series is too short for a plateau (fewer than ``min_blocks``
        blocks at every level) or the denominator is not positive.
    """
    a = np.asarray(a, dtype=float)
    t = np.asarray(t, dtype=float)
    if t.sum() <= 0.0:
        return math.nan, 0, False
    r = a.sum() / t.sum()
    levels = blocking((a - r * t) / t.mean())
    vom, level, ok = blocking_plateau(levels, min_blocks=min_blocks)
    if not math.isfinite(vom):
        return math.nan, 0, False
    return math.sqrt(vom), int(levels["n_blocks"][level]) - 1, ok


def pooled_error(errors, weights=None) -> float:
    """Standard error of the weighted mean sum w_i x_i / sum w_i of independent estimates
    x_i with standard errors ``errors`` (default equal weights): sqrt(sum w_i^2 e_i^2) / sum w_i.

    Parameters
    ----------
    errors : array_like
        Standard errors e_i of the independent estimates.
    weights : array_like, optional
        Weights w_i (default equal).

    Returns
    -------
    float
        The standard error of the weighted mean, in the estimates' unit.
    """
    e = np.asarray(errors, dtype=float)
    w = np.ones_like(e) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    return math.sqrt(float(np.sum(w * w * e * e)))


def choose_error_bar(name, value, err_r, err_b, dof_b, converged, replicas):
    """The reported error bar of one quantity, which estimate it is, and warnings: the one
    rule of every simulated rung.

    R >= FEW_REPLICAS: the replica standard error ``err_r`` (R - 1 degrees of freedom).
    R = 1: the pooled blocking error ``err_b`` (``dof_b`` degrees of freedom; NaN when the
    blocking found none). 1 < R < FEW_REPLICAS: the larger of the two (the replica error
    with R - 1 <= 8 degrees of freedom is itself uncertain by ~1/sqrt(2 (R - 1)), 35 % at
    R = 4, and under-covers; the blocking error pools many blocks).

    Parameters
    ----------
    name : str
        The quantity, for the warnings.
    value : float
        Its estimate.
    err_r : float
        The replica standard error (NaN for one replica).
    err_b : float
        The pooled blocking standard error (NaN when the blocking found no plateau).
    dof_b : int
        Degrees of freedom of the blocking error.
    converged : bool
        Whether every replica's blocking reached its plateau.
    replicas : int
        R, the number of independent replicas.

    Returns
    -------
    (Estimate(value, error), info, warnings)
        ``info``: method, degrees_of_freedom, replica_error, blocking_error, their ratio and
        whether the blocking converged.
    """
    finite_b = math.isfinite(err_b) and err_b > 0
    if (replicas == 1 and finite_b) or (replicas < FEW_REPLICAS and finite_b and err_b > err_r):
        method, err, dof = "blocking", err_b, dof_b
    elif replicas == 1:
        method, err, dof = "blocking", math.nan, 0
    else:
        method, err, dof = "replicas", err_r, replicas - 1
    ratio = err_r / err_b if (finite_b and math.isfinite(err_r)) else math.nan
    warnings = []
    if math.isfinite(ratio) and ratio > 0 and not 1.0 / ERROR_DISAGREEMENT <= ratio <= ERROR_DISAGREEMENT:
        warnings.append(f"{name}: replica and blocking errors differ by a factor {max(ratio, 1 / ratio):.2g} "
                        f"({err_r:.3g} vs {err_b:.3g}): the run may be too short for its correlation time")
    if method == "blocking" and not converged:
        warnings.append(f"{name}: the blocking analysis found no plateau: the error bar is a lower bound")
    info = {"method": method, "degrees_of_freedom": int(dof), "replica_error": err_r,
            "blocking_error": err_b, "ratio": ratio, "converged": bool(converged)}
    return Estimate(value, float(err)), info, warnings


def histogram(edges, counts, samples, moments) -> Histogram:
    """One variable's histogram pooled over replicas, with error bars from their spread.

    Parameters
    ----------
    edges : array_like, shape (nbins + 1,)
        Bin edges of the variable (velocity in L per time unit, omega in rad per time unit).
    counts : array_like, shape (R, nbins)
        Samples per bin, per replica.
    samples : array_like, shape (R,)
        Samples per replica (also those outside the edges).
    moments : array_like, shape (R, 2)
        Per replica, the sums of x^2 and x^4 over all samples.

    Returns
    -------
    Histogram
        ``density`` = pooled counts / (all samples x bin width), so it integrates to the
        fraction of samples inside the edges. Moments are from all samples, about zero (each
        needle velocity component has mean zero by symmetry): variance <x^2>, excess
        kurtosis <x^4>/<x^2>^2 - 3. Error bars from the spread of the replicas weighted by
        their samples; with one replica the Poisson error of the counts and NaN for the
        moments.
    """
    edges = np.asarray(edges, dtype=float)
    c = np.asarray(counts, dtype=float)
    nsamp = np.maximum(np.asarray(samples, dtype=float), 1.0)
    mom = np.asarray(moments, dtype=float)
    width = edges[1] - edges[0]
    replicas = c.shape[0]
    dens = c.sum(0) / (nsamp.sum() * width)
    m2_r = mom[:, 0] / nsamp
    kurt_r = mom[:, 1] / nsamp / m2_r ** 2 - 3.0
    if replicas > 1:
        err = (c / (nsamp[:, None] * width)).std(0, ddof=1) / math.sqrt(replicas)
        var_err = replica_estimate(m2_r, nsamp).error
        kurt_err = replica_estimate(kurt_r, nsamp).error
    else:  # Poisson counting error (ignores correlation between samples)
        err = np.sqrt(c[0]) / (nsamp[0] * width)
        var_err = kurt_err = math.nan
    m2 = mom[:, 0].sum() / nsamp.sum()
    m4 = mom[:, 1].sum() / nsamp.sum()
    return Histogram(edges=edges, density=dens, error=err, variance=Estimate(float(m2), float(var_err)),
                     excess_kurtosis=Estimate(float(m4 / m2 ** 2 - 3.0), float(kurt_err)))
