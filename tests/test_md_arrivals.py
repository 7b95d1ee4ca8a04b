"""The MD's arrival measures (explicit_md.run -> MDResult.arrival_*, returning_fraction,
overlap_fraction): the kernel's flux integrals against a plain sum over the needle's
flights, the ratio-of-ratios error bar against the spread of synthetic replicas, the
dilute limit, equipartition of what an elastic needle meets, and the two far-bath modes."""

import math

import numpy as np
import pytest

from needlebath import Scene, explicit_md
from needlebath._flux import flux_integrals, flux_moments
from needlebath.explicit_md import Replica
from needlebath.explicit_md import _layout
from needlebath.explicit_md import solver
from needlebath.explicit_md.results import ARRIVAL_MEASURES


def _run(alpha, density, collisions, seed, **kw):
    return explicit_md.run(Scene(alpha, density=density, **kw.pop("scene", {})), collisions, replicas=4,
                           seed=seed, bath=False, **kw)


def test_flux_integrals_are_the_sum_over_the_needles_flights():
    """A_FLUX and A_EFLUX are sd f1(|V|/sd) dt and (m sd^3/2) f2(|V|/sd) dt summed over the
    needle's free flights after the burn-in (the flights read back from the needle-disk
    bath's ring, f1 and f2 by quadrature, not the kernel's table): relative 1e-5 (the
    table's interpolation), and the flights' durations add up to A_TIME."""
    s = Scene(0.7, mass_ratio=2.0, density=0.4)
    rep = Replica(s, 20.0, "thermal", np.random.SeedSequence(11), 0.01, far_bath="implicit")
    rep.advance(500)
    rep.reset_statistics()
    n0 = int(rep.cnt[_layout.C_NFLIGHT])
    rep.advance(3000)
    n1 = int(rep.cnt[_layout.C_NFLIGHT])
    assert n1 - n0 < rep.disk.flights.shape[0]
    fl = rep.disk.flights[np.arange(n0 - 1, n1) % rep.disk.flights.shape[0]]
    t_end = rep.fs[_layout.S_TN] + rep.fs[_layout.S_ORIGIN]
    dur = np.diff(np.append(fl[:, _layout.FL_T0], t_end))
    sd = math.sqrt(s.temperature / s.mass_ratio)
    f1, f2 = flux_integrals(np.hypot(fl[:, _layout.FL_VX], fl[:, _layout.FL_VY]) / sd)
    assert rep.acc[_layout.A_TIME] == pytest.approx(dur.sum(), rel=1e-10)
    assert rep.acc[_layout.A_FLUX] == pytest.approx(np.sum(sd * f1 * dur), rel=1e-5)
    assert rep.acc[_layout.A_EFLUX] == pytest.approx(np.sum(0.5 * s.mass_ratio * sd ** 3 * f2 * dur), rel=1e-5)


def _synthetic(rng, replicas, stretches, true):
    """Accumulators and snapshot series of ``replicas`` runs whose stretches add independent
    entries N_k ~ Poisson(50), kinetic energies KE_k ~ Gamma(N_k, true[0]) and flux integrals
    F1_k ~ 50 (1 + 0.1 x), F2_k ~ F1_k true[1] (1 + 0.05 y), so that (KE/N) / (F2/F1) tends
    to true[0] / true[1]."""
    cols = solver._SERIES_COLS
    A = np.zeros((replicas, _layout.NACC))
    snaps = []
    for r in range(replicas):
        n = rng.poisson(50.0, stretches).astype(float)
        ke = rng.gamma(np.maximum(n, 1e-9), true[0])
        f1 = 50.0 * (1 + 0.1 * rng.standard_normal(stretches))
        f2 = f1 * true[1] * (1 + 0.05 * rng.standard_normal(stretches))
        inc = np.zeros((stretches, len(cols)))
        for c, x in ((_layout.A_ENTER, n), (_layout.A_EKIN_FRESH, ke), (_layout.A_FLUX, f1), (_layout.A_EFLUX, f2)):
            inc[:, cols.index(c)] = x
            A[r, c] = x.sum()
        snaps.append(np.cumsum(inc, axis=0))
    return A, snaps


def _tallies(A, snaps):
    """The synthetic accumulators as the tallies of needlebath.arrival_measures (no returning
    entries)."""
    cols = {"entries": _layout.A_ENTER, "fresh_energy": _layout.A_EKIN_FRESH, "equilibrium_flux": _layout.A_FLUX,
            "equilibrium_energy_flux": _layout.A_EFLUX}
    series = [np.diff(sn, axis=0, prepend=0.0) for sn in snaps]
    tallies = {k: A[:, c] for k, c in cols.items()}
    tallies["returning_entries"] = tallies["returning_energy"] = 0.0 * A[:, _layout.A_ENTER]
    stretches = []
    for inc in series:
        d = {k: inc[:, solver._SERIES_COLS.index(c)] for k, c in cols.items()}
        d["returning_entries"] = d["returning_energy"] = 0.0 * d["entries"]
        stretches.append(d)
    return tallies, stretches


def test_ratio_of_ratios_error_bar_covers_the_spread():
    """The linearised error bar of a ratio of ratios (needlebath.arrival_measures, the fresh
    arrival temperature), from replicas and from blocking, is the spread of the estimate
    over 300 independent synthetic data sets (8 replicas of 64 stretches each) within 15 %
    (the rms of 300 replica errors, each with 7 degrees of freedom, scatters by ~2 %; the
    spread's own standard error is 4 %); for one factor up and one down (the arrival flux)
    it is the plain ratio's estimate, value and error."""
    from needlebath.arrival_measures import arrival_measures, ratio_estimate
    rng = np.random.default_rng(5)
    vals, err_rep, err_blk = [], [], []
    for _ in range(300):
        A, snaps = _synthetic(rng, 8, 64, (1.3, 2.0))
        info = {}
        e = arrival_measures(*_tallies(A, snaps), 1.0, [], info)[0]["arrival_temperature_fresh"]
        vals.append(e.value)
        err_rep.append(info["arrival_temperature_fresh"]["replica_error"])
        err_blk.append(info["arrival_temperature_fresh"]["blocking_error"])
    spread = np.std(vals, ddof=1)
    assert np.mean(vals) == pytest.approx(0.65, abs=4 * spread / math.sqrt(300))  # k = 4
    for err in (err_rep, err_blk):
        assert math.sqrt(np.mean(np.square(err))) == pytest.approx(spread, rel=0.15)
    A, snaps = _synthetic(rng, 4, 64, (1.3, 2.0))
    i1, i2 = {}, {}
    tallies, stretches = _tallies(A, snaps)
    a = arrival_measures(tallies, stretches, 2.0, [], i1)[0]["arrival_flux"]
    b = ratio_estimate("x", tallies["entries"], tallies["equilibrium_flux"], [s["entries"] for s in stretches],
                       [s["equilibrium_flux"] for s in stretches], 0.5, [], i2)
    assert a.value == pytest.approx(b.value, rel=1e-12) and a.error == pytest.approx(b.error, rel=1e-9)
    assert i1["arrival_flux"]["blocking_error"] == pytest.approx(i2["x"]["blocking_error"], rel=1e-9)


@pytest.fixture(scope="module")
def dilute():
    """alpha = 0.9, M = m at n L^2 = 0.01 and 0.1 (2e5 and 1e5 collisions, 4 replicas)."""
    return _run(0.9, 0.01, 200_000, 1), _run(0.9, 0.1, 100_000, 1)


def test_dilute_bath_meets_the_equilibrium_flux(dilute):
    """At n L^2 = 0.01 the needle meets the equilibrium bath: arrival flux and temperature
    within 3 % of 1 and within k = 4 error bars (measured 1.0006(22), 1.0013(19)); returning
    entries and overlapped encounters are rare (measured 0.09 % and 1.6 %) and rarer than
    at n L^2 = 0.1 (0.72 % and 15 %), by more than k = 4 combined error bars."""
    lo, hi = dilute
    for q in ("arrival_flux", "arrival_temperature"):
        v = getattr(lo, q)
        assert abs(v.value - 1) < 0.03 and abs(v.value - 1) < 4 * v.error, (q, v)  # k = 4
    for q in ("returning_fraction", "overlap_fraction"):
        a, b = getattr(lo, q), getattr(hi, q)
        assert a.value < 0.03, (q, a)
        assert b.value - a.value > 4 * math.hypot(a.error, b.error), (q, a, b)  # k = 4
    for r in dilute:
        assert all(math.isfinite(getattr(r, q).error) for q in ARRIVAL_MEASURES)


def _wrong_at_rest(r):
    """The arrival flux and temperature with the denominators of a needle at rest (V = 0):
    n L sd f1(0) per unit time and (m sd^2/2) f2(0)/f1(0)."""
    s = r.scene
    sd = math.sqrt(s.temperature / s.mass_ratio)
    f1, f2 = flux_moments(0.0)
    d = r.diagnostics
    flux = r.arrival_flux.value * d["equilibrium_entry_rate"] / (s.density * sd * f1)
    temp = r.arrival_temperature.value * d["equilibrium_entry_energy"] / (0.5 * s.mass_ratio * sd ** 2 * f2 / f1)
    return flux, temp


@pytest.mark.parametrize("density", [0.1, 1.0, 3.0])
def test_elastic_needle_meets_the_equilibrium_bath(density):
    """alpha = 1: the bath round the needle is the ideal gas whatever the needle does
    (Gibbs), so what enters its disk is the equilibrium flux at its instantaneous velocity:
    arrival flux and temperature equal 1 within k = 4 error bars (3e5 collisions, 4
    replicas; measured 0.9985(18), 1.0015(15) at n L^2 = 0.1, 1.0019(20), 1.0015(16) at 1,
    0.9988(17), 1.0017(23) at 3). The test has teeth: the denominators of a needle at rest
    (V = 0) give 1.41-1.42 and 0.834 at every density, more than 50 error bars away. The
    fresh and returning entries' temperatures are not 1 (returning points are the slow
    ones that come back: 0.37, 0.31, 0.30; the fresh ones 1.006, 1.028, 1.039)."""
    r = _run(1.0, density, 300_000, 2)
    for q in ("arrival_flux", "arrival_temperature"):
        v = getattr(r, q)
        assert abs(v.value - 1) < 4 * v.error, (q, v)  # k = 4
    wf, wt = _wrong_at_rest(r)
    assert abs(wf - 1) > 50 * r.arrival_flux.error and abs(wt - 1) > 50 * r.arrival_temperature.error
    ret = r.arrival_temperature_returning
    assert 1 - ret.value > 10 * ret.error


def test_far_bath_modes_meet_the_same_bath():
    """The explicit 20 L window and the needle-disk bath give the same arrival measures
    within k = 4 combined error bars (alpha = 0.5, M = m, n L^2 = 0.3, 1e5 collisions
    each). Measured: arrival flux 1.0063(35) against 1.0166(35), 2.1 combined error bars
    apart, the largest difference of the six (the 20 L window holds a fixed number of
    points and is ~1 % depleted near the needle, tests/test_md_needle_disk.py); overlap
    fractions 0.4464(26) and 0.4508(24)."""
    e = _run(0.5, 0.3, 100_000, 4, far_bath="explicit")
    i = _run(0.5, 0.3, 100_000, 4, far_bath="implicit")
    for q in ARRIVAL_MEASURES:
        a, b = getattr(e, q), getattr(i, q)
        assert abs(a.value - b.value) < 4 * math.hypot(a.error, b.error), (q, a, b)  # k = 4


def test_md_cli_prints_and_records_the_arrival_measures(capsys):
    import json

    from needlebath.cli import main

    argv = ["md", "--alpha", "0.8", "--density", "0.3", "--collisions", "3000", "--replicas", "2", "--seed", "5"]
    assert main(argv + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for q in ARRIVAL_MEASURES:
        assert math.isfinite(d[q]) and math.isfinite(d[q + "_err"]) and q in d["error_bars"], q
    assert 0.9 < d["arrival_flux"] < 1.1 and 0 < d["returning_fraction"] < d["overlap_fraction"] < 1
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "arrivals" in out and "returning" in out and "overlapped" in out
    assert f"{d['arrival_flux']:.4f}" in out


def test_a_replica_without_returning_entries_weighs_nothing():
    """A replica with an empty denominator (no returning entry) drops out of the pooled ratio
    instead of making it NaN: the pooled value is that of the others, sum(a) / sum(d)."""
    from needlebath.arrival_measures import ratio_estimate
    a, d = np.array([2.0, 0.0, 3.0, 5.0]), np.array([4.0, 0.0, 5.0, 10.0])
    e = ratio_estimate("x", a, d, None, None, 1.0, [], {})
    assert e.value == pytest.approx(10.0 / 19.0, rel=1e-12) and math.isfinite(e.error) and e.error > 0
