"""The fed encounter rung (needlebath.dsmc.arrivals): the encounter operator fed the arrivals
an MD measured, where the answer is known.

Statistical comparisons use fixed seeds and |a - b| <= k sigma with k written next to
them; sigma combines the error bars of both sides in quadrature.
"""

from __future__ import annotations

import math

import pytest

from needlebath import InputError, Scene, dsmc
from needlebath.dsmc import Arrivals
from needlebath.dsmc.arrivals import from_record, input_error

K_SIGMA = 4.0
SCENE = Scene(0.5)
COLLISIONS = 300_000


def _run(seed, arrivals=None, collisions=COLLISIONS, replicas=8, **kw):
    return dsmc.run(SCENE, collisions, replicas=replicas, seed=seed, operator="encounter", workers=2, arrivals=arrivals,
                    **kw)


@pytest.fixture(scope="module")
def plain():
    """The plain encounter limit at alpha = 0.5, M = m (seed 1)."""
    return _run(1)


def _within(a, b, what, k=K_SIGMA, scale=1.0):
    """|a - scale b| <= k combined error bars, for Estimates a and b."""
    err = math.hypot(a.error, scale * b.error)
    assert err > 0 and abs(a.value - scale * b.value) <= k * err, (
        f"{what}: {a.value:.5f} vs {scale * b.value:.5f}, {abs(a.value - scale * b.value) / err:.1f} sigma (k = {k})")


def test_the_equilibrium_bath_is_the_plain_encounter_limit_bit_for_bit():
    """Arrivals() (flux 1, T_f = 1, f = 0) draws the returning process never and the fresh one
    as the plain operator draws its bath: the same numbers, run and relax alike."""
    kw = dict(replicas=3, seed=5, operator="encounter", workers=1)
    a = dsmc.run(SCENE, 20_000, **kw)
    b = dsmc.run(SCENE, 20_000, arrivals=Arrivals(), **kw)
    c = dsmc.run(SCENE, 20_000, arrivals={"returning_temperature": 0.5}, **kw)  # f = 0: T_r plays no part
    for r in (b, c):
        assert (r.gamma_T, r.gamma_R, r.entries, r.cost.events) == (a.gamma_T, a.gamma_R, a.entries, a.cost.events)
    assert a.arrivals is None and b.arrivals == Arrivals().to_dict() == b.to_dict()["arrivals"]
    assert dict(b.provenance.parameters)["arrivals"] == b.arrivals and "arrivals" not in dict(a.provenance.parameters)
    ra = dsmc.relax(SCENE, 2.0, 0.3, [0.0, 3.0], replicas=50, seed=2, operator="encounter")
    rb = dsmc.relax(SCENE, 2.0, 0.3, [0.0, 3.0], replicas=50, seed=2, operator="encounter", arrivals=Arrivals())
    assert (ra.gamma_T.tolist(), ra.gamma_R.tolist()) == (rb.gamma_T.tolist(), rb.gamma_R.tolist())
    assert rb.to_dict()["parameters"]["arrivals"] == Arrivals().to_dict()


def test_a_constant_rate_factor_only_rescales_the_clock():
    """flux 2 against 1 (two processes, f = 0.3, T_r = 0.7): every wait is halved exactly, the
    same random numbers are drawn, so with a burn-in in collisions the time averages are the
    same numbers and only the collision frequency doubles (10 replicas: the error bars are
    the replicas' spread; the blocking grid is in absolute time, its bins hold twice the
    encounters)."""
    kw = dict(collisions=40_000, burn_in_collisions=2000, replicas=10)
    one = _run(3, Arrivals(1.0, 1.0, 0.7, 0.3), **kw)
    two = _run(3, Arrivals(2.0, 1.0, 0.7, 0.3), **kw)
    assert (one.gamma_T, one.gamma_R) == (two.gamma_T, two.gamma_R)
    assert two.collision_frequency.value == pytest.approx(2.0 * one.collision_frequency.value, rel=1e-12)


def test_equilibrium_fluxes_superposed_are_the_encounter_limit(plain):
    """All temperatures 1 with f = 0.3: two independent equilibrium fluxes of rates 0.7 and 0.3
    are one equilibrium flux; the plain limit within k = 4."""
    fed = _run(2, Arrivals(1.0, 1.0, 1.0, 0.3))
    assert fed.gamma_T.error < 3e-3
    for q in ("gamma_T", "gamma_R"):
        _within(getattr(fed, q), getattr(plain, q), q)   # k = 4


def test_a_hotter_bath_heats_the_needle_in_proportion(plain):
    """T_f = 1.2, f = 0: the dilute limit scales with the bath temperature, gamma = 1.2 x the
    plain encounter gamma within k = 4."""
    fed = _run(4, Arrivals(1.0, 1.2, 1.0, 0.0))
    for q in ("gamma_T", "gamma_R"):
        _within(getattr(fed, q), getattr(plain, q), q, scale=1.2)   # k = 4


@pytest.mark.parametrize("returning_temperature", [0.5, 1.5])
def test_the_returning_points_weigh_about_their_share(plain, returning_temperature):
    """The input-error model (dsmc.arrivals.input_error) takes gamma = g0 ((1 - f) T_f + f T_r):
    the returning points' weight w = (gamma/g0 - 1)/(T_r - 1) is their entry share f to first
    order. Measured with the self-consistent rung at f = 0.3 (2e6 collisions, 16 replicas):
    w = 0.286(4), 0.308(6) for T_r = 0.5 and 0.267(5), 0.253(7) for T_r = 1.5 (gamma_T,
    gamma_R). The test: w within 20 % of f, beyond k = 4 error bars of w."""
    f = 0.3
    fed = _run(6, Arrivals(1.0, 1.0, returning_temperature, f))
    for q in ("gamma_T", "gamma_R"):
        x, y = getattr(fed, q), getattr(plain, q)
        ratio = x.value / y.value
        ratio_err = ratio * math.hypot(x.error / x.value, y.error / y.value)
        w, w_err = (ratio - 1.0) / (returning_temperature - 1.0), ratio_err / abs(returning_temperature - 1.0)
        assert abs(w - f) <= 0.2 * f + K_SIGMA * w_err, f"{q}: w = {w:.3f} +- {w_err:.3f} against f = {f}"


#: The fed rung held to its targets: M = m at the MD's arrivals of alpha = 0.5, n L^2 = 1, a
#: cold returning process at f = 0.3, a hot and a cold bath (the needle at several
#: temperatures), and a light needle (m/M = 10: its speed, over the points' thermal speed,
#: is largest, and so is the V-dependence of the entry rates).
SELF_CONSISTENT_CASES = [
    (Scene(0.5), Arrivals(1.0, 1.016, 0.186, 0.042)),
    (Scene(0.5), Arrivals(1.0, 1.0, 0.2, 0.3)),
    (Scene(0.5), Arrivals(1.0, 1.5, 0.5, 0.3)),
    (Scene(0.2, mass_ratio=0.1), Arrivals(1.0, 0.6, 0.2, 0.3)),
    (Scene(0.9, mass_ratio=10.0), Arrivals(1.0, 1.0, 0.2, 0.3)),
]


@pytest.mark.parametrize("scene, target", SELF_CONSISTENT_CASES)
def test_the_fed_rung_reproduces_the_arrivals_it_is_fed(scene, target):
    """The fed rung's own arrival measures, by the MD's estimators
    (needlebath.arrival_measures), equal its targets within k = 3 of their error bars
    (16 replicas). Solved for a needle at rest instead, the cold process's share and
    temperature miss by 15-200 error bars (f 0.38 against 0.30, T_r 0.173 against 0.2 at
    alpha = 0.5, M = m)."""
    k = 3.0
    r = dsmc.run(scene, 400_000, replicas=16, seed=7, operator="encounter", workers=2, arrivals=target)
    assert r.arrival_processes is not None and r.diagnostics["pilot_collisions"] > 0
    for name, want in (("arrival_flux", target.flux), ("arrival_temperature_fresh", target.fresh_temperature),
                       ("arrival_temperature_returning", target.returning_temperature),
                       ("returning_fraction", target.returning_fraction)):
        got = getattr(r, name)
        assert 0 < got.error and abs(got.value - want) <= k * got.error, (
            f"{name}: {got.value:.5f} +- {got.error:.5f} against {want} ({(got.value - want) / got.error:+.1f} sigma)")


def test_the_plain_limit_measures_the_equilibrium_bath(plain):
    """The plain encounter limit's own arrivals are the equilibrium bath's: flux 1, temperature
    1 within k = 4, no returning entries."""
    for name in ("arrival_flux", "arrival_temperature_fresh", "arrival_temperature"):
        got = getattr(plain, name)
        assert abs(got.value - 1.0) <= K_SIGMA * got.error, f"{name}: {got}"
    assert plain.returning_fraction.value == 0.0 and plain.arrival_processes is None


def test_the_solve_inverts_the_expected_measures():
    """dsmc.arrivals.solve returns processes whose expected measures over the given speed
    distribution are the targets (to 1e-10), for a needle far from rest, and the processes
    of a needle at rest for a needle at rest."""
    from needlebath.dsmc.arrivals import at_rest, expected_measures, solve
    import numpy as np
    speeds = np.linspace(0.005, 4.0, 400)
    weights = speeds * np.exp(-speeds ** 2 / 0.8)   # a 2-d Maxwellian at gamma_T = 0.4
    target = Arrivals(1.1, 1.05, 0.2, 0.3)
    for scene in (Scene(0.5), Scene(0.5, mass_ratio=10.0)):
        got = expected_measures(solve(target, speeds, weights, scene), speeds, weights, scene)
        for name, want in (("arrival_flux", 1.1), ("arrival_temperature_fresh", 1.05),
                           ("arrival_temperature_returning", 0.2), ("returning_fraction", 0.3)):
            assert got[name] == pytest.approx(want, rel=1e-10), name
    rest = solve(target, np.array([0.0]), np.array([1.0]), SCENE)
    for a, b in zip(rest.kernel_rates(), at_rest(target).kernel_rates()):
        assert a == pytest.approx(b, rel=1e-10)


def test_input_error_of_a_common_temperature():
    """With f = 0 only T_f enters, and gamma is proportional to it: err = gamma err(T_f)/T_f
    (the exact scaling); the flux's error plays no part."""
    rec = {"arrival_temperature_fresh_err": 0.02, "arrival_flux_err": 0.5, "returning_fraction_err": 0.0}
    assert input_error(rec, Arrivals(1.0, 0.8, 1.0, 0.0), 0.4) == pytest.approx(0.4 * 0.02 / 0.8, rel=1e-12)
    # with returning points at the fresh temperature, f's error does not enter either
    rec = {"arrival_temperature_fresh_err": 0.0, "returning_fraction_err": 0.1}
    assert input_error(rec, Arrivals(1.0, 0.9, 0.9, 0.2), 0.4) == 0.0


def test_arrivals_from_an_md_record():
    rec = {"arrival_flux": 0.98, "arrival_temperature_fresh": 0.97, "arrival_temperature_returning": 0.9,
           "returning_fraction": 0.05}
    assert from_record(rec) == Arrivals(0.98, 0.97, 0.9, 0.05)
    assert from_record({k: v for k, v in rec.items() if k != "arrival_flux"}) is None     # not measured
    assert from_record(dict(rec, returning_fraction=0.0, arrival_temperature_returning=None)) == \
        Arrivals(0.98, 0.97, 1.0, 0.0)                              # no returning points: T_r irrelevant
    assert from_record(dict(rec, returning_fraction=1.5)) is None and from_record(None) is None


@pytest.mark.parametrize("arrivals, match", [
    (dict(fresh_temperature=-1.0), "fresh_temperature"),
    (dict(returning_temperature=0.0), "returning_temperature"),
    (dict(returning_fraction=1.2), "returning_fraction"),
    (dict(returning_fraction=-0.1), "returning_fraction"),
    (dict(flux=float("nan")), "flux"),
    (dict(fresh_temperature=float("inf")), "fresh_temperature"),
    (dict(flux="fast"), "flux"),
    (dict(temperature=1.0), "unknown arrivals field"),
    ("hot", "arrivals must be"),
])
def test_bad_arrivals_are_one_line_input_errors(arrivals, match):
    for call in (lambda: dsmc.run(SCENE, 1000, operator="encounter", arrivals=arrivals),
                 lambda: dsmc.relax(SCENE, 1.0, 1.0, [0.0, 1.0], replicas=2, operator="encounter",
                                    arrivals=arrivals)):
        with pytest.raises(InputError, match=match) as info:
            call()
        assert "\n" not in str(info.value)
    if isinstance(arrivals, dict) and "temperature" not in arrivals:
        with pytest.raises(InputError, match=match):
            Arrivals(**arrivals)


def test_arrivals_need_the_encounter_operator():
    with pytest.raises(InputError, match="encounter operator only") as info:
        dsmc.run(SCENE, 1000, arrivals=Arrivals())
    assert "\n" not in str(info.value)
