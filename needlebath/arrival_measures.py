"""The arrival measures: what enters the needle's disk, against the equilibrium bath at the
needle's own velocity. One implementation for every rung that tallies entries (the MD's
needle-disk bath and the fed encounter rung), so that a rung fed measured arrivals is held
to its inputs by the estimator that measured them.

A rung tallies, over its run (per replica, and per stretch of the run for the blocking
errors), six sums, the columns :data:`TALLIES`:

============================  ===============================================================
``entries``                   points that entered the needle's disk (radius L/2)
``returning_entries``         those of points that touched the needle before
``fresh_energy``              sum of m u^2/2 over the fresh entries (u: the point's velocity)
``returning_energy``          sum of m u^2/2 over the returning entries
``equilibrium_flux``          int E|u - V| dt: n L times it is the number of entries an
                              equilibrium bath at T would make into the disk moving at the
                              needle's velocity V(t) (``needlebath._flux``)
``equilibrium_energy_flux``   int E[abs(u - V) m u^2/2] dt, the kinetic energy they would bring
============================  ===============================================================

The measures (:func:`arrival_measures`), each a ratio of sums pooled over replicas:

* ``arrival_flux`` = entries / (n L equilibrium_flux): 1 in the equilibrium bath;
* ``returning_fraction`` f = returning_entries / entries;
* ``arrival_temperature_fresh`` = (fresh_energy / fresh entries) / (equilibrium_energy_flux /
  equilibrium_flux): the mean kinetic energy of a fresh entry over that of an equilibrium
  entry at the same needle velocities, i.e. T_fresh / T for a Maxwellian flux;
* ``arrival_temperature_returning``, ``arrival_temperature``: the same for the returning and
  for all entries.

Each error bar follows the one rule of every rung (:func:`needlebath.stats.choose_error_bar`)
on the first-order linearisation of its ratio; :func:`arrival_measures` also returns the
correlation coefficients of the three inputs of the fed rung (the two temperatures share
their denominator, the returning temperature and f their returning entries).
"""

from __future__ import annotations

import math

import numpy as np

from needlebath.result import Estimate
from needlebath.stats import choose_error_bar, pooled_error, ratio_blocking_error, replica_estimate

__all__ = ["TALLIES", "MEASURES", "FED_INPUTS", "ratio_estimate", "arrival_measures"]

#: The six sums a rung tallies (module docstring), in this order.
TALLIES = ("entries", "returning_entries", "fresh_energy", "returning_energy", "equilibrium_flux",
           "equilibrium_energy_flux")
#: The measures :func:`arrival_measures` returns.
MEASURES = ("arrival_flux", "arrival_temperature", "arrival_temperature_fresh", "arrival_temperature_returning",
            "returning_fraction")
#: The measures that fix the fed rung's arrivals, whose correlations are returned (the
#: flux only sets its clock).
FED_INPUTS = ("arrival_temperature_fresh", "arrival_temperature_returning", "returning_fraction")


def ratio_estimate(name, a, d, sa, sd, scale, warnings, error_bars):
    """scale * sum(a) / sum(d), pooled over replicas, with the error bar of the one rule.

    Parameters
    ----------
    name : str
        The quantity's name (for ``error_bars`` and the warnings).
    a, d : ndarray, shape (R,)
        Per-replica totals of the numerator and the denominator.
    sa, sd : list of ndarray or None
        Each replica's increments of ``a`` and ``d`` over the stretches of its run (for the
        blocking error); None: replica errors only.
    scale : float
        Constant factor of the ratio.
    warnings : list
        Appended the rule's warnings.
    error_bars : dict
        Gains ``error_bars[name]``, how the error bar was made.

    Returns
    -------
    Estimate
        The replica mean weighted by d (a replica with d = 0 weighs nothing), with the
        replica error, or the blocking error of the ratio where the rule takes it.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        # a replica with an empty denominator (no returning entry, say) weighs nothing
        ratios = np.where(d != 0, scale * a / np.where(d != 0, d, 1.0), 0.0)
        rep = replica_estimate(ratios, d) if d.sum() > 0 else Estimate(math.nan, math.nan)
    err_b, dof_b, conv = math.nan, 0, False
    if sa is not None:
        blk = [ratio_blocking_error(x, y) for x, y in zip(sa, sd)]
        if all(math.isfinite(b[0]) for b in blk):
            err_b = scale * pooled_error([b[0] for b in blk], d)
            dof_b, conv = sum(b[1] for b in blk), all(b[2] for b in blk)
    est, info, warn = choose_error_bar(name, rep.value, rep.error, err_b, dof_b, conv, len(a))
    error_bars[name] = info
    warnings.extend(warn)
    return est


def _linearised(up, down, tallies, series):
    """R = prod S(up_j) / prod S(down_j), each factor S(f) = sum over replicas (and stretches)
    of the tally ``f``. To first order R = R0 + sum_k g_k over the units k (replicas, or
    stretches of every replica), g_k = R0 sum_f (+-1) (f_k / S(f) - d_k / S(d)) (+ up, - down;
    d = the first factor down). Returns (R0, a, d, sa, sd): per replica a = R0 d + S(d) g and
    d, whose ratio has the value R0 and that linearisation, and the same per stretch (None
    without series)."""
    S = [tallies[f].sum() for f in up + down]
    if min(S[len(up):]) <= 0:
        return math.nan, None, None, None, None
    if min(S[: len(up)]) <= 0:  # an empty numerator: the ratio is 0 in every unit
        d = tallies[down[0]]
        return 0.0, 0.0 * d, d, (None if series is None else [0.0 * s[down[0]] for s in series]), \
            (None if series is None else [s[down[0]] for s in series])
    r0 = math.prod(S[: len(up)]) / math.prod(S[len(up):])
    signs = [1.0] * len(up) + [-1.0] * len(down)
    first, dtot = down[0], S[len(up)]

    def lin(get):
        return r0 * sum(sg * (get(f) / st - get(first) / dtot) for sg, f, st in zip(signs, up + down, S))

    d = tallies[first]
    a = r0 * d + dtot * lin(lambda f: tallies[f])
    if series is None:
        return r0, a, d, None, None
    sd = [s[first] for s in series]
    sa = [r0 * s[first] + dtot * lin(lambda f, s=s: s[f]) for s in series]
    return r0, a, d, sa, sd


def arrival_measures(tallies, series, density, warnings, error_bars):
    """The arrival measures of the module docstring from a rung's tallies.

    Parameters
    ----------
    tallies : dict of str to ndarray, shape (R,)
        Per-replica totals of each of :data:`TALLIES` (energies in M L^2 / time^2 units,
        fluxes in L / time x time: the integrals of the module docstring with L = 1).
    series : list of dict of str to ndarray, or None
        Each replica's increments of the tallies over the stretches of its run (for the
        blocking errors and the correlations); None: replica errors and replica-level
        correlations only.
    density : float
        n L^2 of the equilibrium bath the flux is measured against.
    warnings : list
        Appended the error-bar rule's warnings.
    error_bars : dict
        Gains an entry per measure: how its error bar was made.

    Returns
    -------
    (measures, correlation)
        ``measures``: an :class:`needlebath.result.Estimate` per name of :data:`MEASURES`;
        ``correlation``: the correlation coefficients of the estimates of
        :data:`FED_INPUTS`, keyed ``"a:b"``, read off the linearised contributions of the
        stretches (of the replicas without series); NaN where undefined.
    """
    t = {k: np.asarray(tallies[k], dtype=float) for k in TALLIES}
    t["fresh_entries"] = t["entries"] - t["returning_entries"]
    t["energy"] = t["fresh_energy"] + t["returning_energy"]
    ser = None
    if series is not None:
        ser = [{k: np.asarray(s[k], dtype=float) for k in TALLIES} for s in series]
        for s in ser:
            s["fresh_entries"] = s["entries"] - s["returning_entries"]
            s["energy"] = s["fresh_energy"] + s["returning_energy"]
    forms = {
        "arrival_flux": (("entries",), ("equilibrium_flux",), 1.0 / density),
        "returning_fraction": (("returning_entries",), ("entries",), 1.0),
        "arrival_temperature": (("energy", "equilibrium_flux"), ("entries", "equilibrium_energy_flux"), 1.0),
        "arrival_temperature_fresh": (("fresh_energy", "equilibrium_flux"),
                                      ("fresh_entries", "equilibrium_energy_flux"), 1.0),
        "arrival_temperature_returning": (("returning_energy", "equilibrium_flux"),
                                          ("returning_entries", "equilibrium_energy_flux"), 1.0),
    }
    out, contrib = {}, {}
    for name in MEASURES:
        up, down, scale = forms[name]
        r0, a, d, sa, sd = _linearised(list(up), list(down), t, ser)
        if a is None:
            est, info, warn = choose_error_bar(name, math.nan, math.nan, math.nan, 0, False, len(t["entries"]))
            error_bars[name] = info
            out[name] = est
            continue
        out[name] = ratio_estimate(name, a, d, sa, sd, scale, warnings, error_bars)
        # the units' contributions to the estimate's deviation, (a - R0 d) / S(d)
        units = (np.concatenate([x - r0 * y for x, y in zip(sa, sd)]) if sa is not None else a - r0 * d)
        contrib[name] = units / d.sum()
    corr = {}
    for i, p in enumerate(FED_INPUTS):
        for q in FED_INPUTS[i + 1:]:
            x, y = contrib.get(p), contrib.get(q)
            c = math.nan
            if x is not None and y is not None:
                den = math.sqrt(float(np.sum(x * x) * np.sum(y * y)))
                c = float(np.sum(x * y)) / den if den > 0 else math.nan
            corr[f"{p}:{q}"] = c
    return out, corr
