"""The encounter operator (rung 3, the exact dilute limit; needlebath.dsmc.encounter).

Statistical comparisons use fixed seeds and |a - b| <= k sigma with k written next to
them; sigma combines the error bars of both sides in quadrature.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from needlebath import InputError, Scene, dsmc
from needlebath.dsmc import encounter as E
from needlebath.dsmc import contact as K
from needlebath.dsmc import EncounterResult

K_SIGMA = 4.0


def _check_within(value, target, error, k=K_SIGMA, what=""):
    assert math.isfinite(error) and error > 0, f"{what}: no error bar ({error})"
    assert abs(value - target) <= k * error, (
        f"{what}: {value:.6f} vs {target:.6f}, {abs(value - target) / error:.1f} sigma (k = {k})")


# --- equipartition at alpha = 1 (catches both traps of docs/physics.md "The dilute limit is an encounter operator") ----------------------

@pytest.mark.parametrize("scene, collisions", [
    (Scene(1.0), 4 * 10**6),
    (Scene(1.0, mass_ratio=5.0, inertia=1 / 16, density=0.1), 4 * 10**6),
])
def test_equipartition_at_alpha_1(scene, collisions):
    """gamma_T = gamma_R = 1 to a few 0.1 %: trap 2 (the finite-n rotation kept between
    instantaneous encounters) gives gamma_T ~1.5 % high at n L^2 = 1 and trap 1 (starting
    from the contact operator's sampled contact) gamma_R ~0.68."""
    r = dsmc.run(scene, collisions, replicas=16, seed=11, operator="encounter", workers=2)
    assert isinstance(r, EncounterResult) and r.operator == "encounter"
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert est.error < 2e-3, f"{q}: error bar {est.error} too large for a 0.3 % test"
        _check_within(est.value, 1.0, est.error, what=q)   # k = 4
    assert r.capped_encounters == 0 and r.diagnostics["anomalies"] == 0
    assert r.hops_per_collision.value == 0.0  # no regularisation at alpha = 1


@pytest.mark.slow
def test_equipartition_at_alpha_1_to_a_tenth_of_a_percent():
    r = dsmc.run(Scene(1.0), 10**8, replicas=32, seed=12, operator="encounter", workers=2)
    for q in ("gamma_T", "gamma_R"):
        est = getattr(r, q)
        assert est.error < 2.5e-4
        _check_within(est.value, 1.0, est.error, what=q)   # k = 4: |gamma - 1| < 0.1 %
        assert abs(est.value - 1.0) < 1e-3


# --- kernel pieces ------------------------------------------------------------------------

def _random_encounters(rng, count, omega_scale=math.sqrt(12.0)):
    """Needle and entering-point states: v, u ~ N(0, 1) per component, omega ~ N(0, 12)."""
    for _ in range(count):
        v = rng.normal(size=2)
        u = rng.normal(size=2)
        yield v, omega_scale * rng.normal(), u, rng.uniform(-0.5, 0.5), rng.uniform(0.0, 2.0 * math.pi)


def test_one_implementation_of_the_contact_and_the_generator():
    """The MD and the encounter operator call the same first-contact search, side-on-entry
    rule and contact rule, and draw fresh entries into the needle's disk from the same arrival
    process; the DSMC and the MD draw from the same generator."""
    from needlebath import _contact, _rng
    from needlebath.explicit_md import _bath_implicit
    from needlebath.explicit_md import _events
    from needlebath.explicit_md import _schedule

    for KM, name in ((_schedule, "first_contact"), (_schedule, "entry_side"), (_schedule, "chord_exit"),
                     (_events, "contact_impulse"), (_events, "contact_lever")):
        assert getattr(KM, name) is getattr(_contact, name)
        assert getattr(E, name) is getattr(_contact, name)
    assert _events.rand_open is _rng.uniform_open
    assert _events.rand_normal is _rng.normal_box_muller is _bath_implicit.rand_normal
    from needlebath import _arrivals

    assert E.next_entry is _arrivals.next_entry and _bath_implicit.next_entry is _arrivals.next_entry
    assert _rng.normal is _arrivals.normal and K.uniform is _rng.uniform


@pytest.mark.parametrize("alpha", [1.0, 0.5, 0.2])
def test_encounter_kernel_against_the_plain_two_body_reference(alpha):
    """Same entries: the kernel's contacts (number, hops) and outgoing velocities equal the
    plain stepping reference's (grid-scan contact search, the rule written out), over
    encounters with up to tens of contacts at alpha = 0.2."""
    from needlebath.reference import encounter as R

    rng = np.random.default_rng(7)
    contacts = 0
    for v, om, u, b, th in _random_encounters(rng, 60):
        tal = E.new_tally()
        out = E.encounter(v[0], v[1], om, u[0], u[1], b, th, 1.0, 1 / 12, alpha, 0.01, 10**5, tal)
        rv, rom, ru, cont = R.encounter(v, om, u, b, th, restitution=alpha, collapse_speed=0.01, m=1.0,
                                        inertia=1 / 12)
        kinds = [c[2] for c in cont]
        assert out[5] == len(cont) and tal[E.X_HOPS] == kinds.count("hop")
        assert tal[E.X_COLL] == kinds.count("collision")
        np.testing.assert_allclose(out[:5], [rv[0], rv[1], rom, ru[0], ru[1]], rtol=0, atol=1e-8)
        contacts += len(cont)
    assert contacts > 40  # the cases do collide


def test_energy_and_momentum_conserved_in_each_encounter_at_alpha_1():
    """alpha = 1: M v^2/2 + I omega^2/2 + m u^2/2 and M v + m u are conserved by every
    encounter to roundoff (no v_c regularisation at alpha = 1), also with m/M = 5."""
    rng = np.random.default_rng(8)
    worst_e = worst_p = 0.0
    hits = 0
    for m, inertia in ((1.0, 1 / 12), (5.0, 1 / 16), (0.2, 1 / 12)):
        for v, om, u, b, th in _random_encounters(rng, 2000):
            tal = E.new_tally()
            vx, vy, om2, ux, uy, n_contacts, _, _ = E.encounter(v[0], v[1], om, u[0], u[1], b, th, m, inertia,
                                                                 1.0, 0.01, 10**5, tal)
            e0 = 0.5 * (v @ v) + 0.5 * inertia * om ** 2 + 0.5 * m * (u @ u)
            e1 = 0.5 * (vx * vx + vy * vy) + 0.5 * inertia * om2 ** 2 + 0.5 * m * (ux * ux + uy * uy)
            worst_e = max(worst_e, abs(e1 - e0) / e0)
            p0 = v + m * u
            worst_p = max(worst_p, abs(vx + m * ux - p0[0]), abs(vy + m * uy - p0[1]))
            hits += n_contacts > 0
    assert hits > 1000
    assert worst_e < 1e-13, worst_e
    assert worst_p < 1e-13, worst_p


def test_a_needle_that_cannot_turn_has_no_recollisions():
    """omega = 0 and I = inf: the relative path of the point is a straight line reflected
    once at the segment, so every encounter has at most one contact, omega stays 0."""
    rng = np.random.default_rng(9)
    tal = E.new_tally()
    hits = 0
    for alpha in (1.0, 0.5, 0.0):
        for v, _, u, b, th in _random_encounters(rng, 2000):
            out = E.encounter(v[0], v[1], 0.0, u[0], u[1], b, th, 1.0, math.inf, alpha, 0.01, 10**5, tal)
            assert out[5] <= 1 and out[2] == 0.0
            hits += out[5]
    assert hits > 1500
    assert tal[E.X_RECOLL] == 0 and tal[E.X_CONTACTS] == hits


def test_first_contact_search_of_an_encounter_against_the_brute_force_scan():
    """The shared search (needlebath._contact.first_contact) on encounter geometry: a point
    entering the disk at the rim, and the same point after its first contact; against the
    MD tests' brute-force scan (needlebath.reference.contact.first_contact_scan)."""
    from needlebath._contact import CONTACT_EPS, first_contact
    from needlebath.reference.encounter import entry_position
    from needlebath.reference.contact import disk_window, first_contact_scan, signed_distance

    rng = np.random.default_rng(10)
    found = none = 0
    for v, om, u, b, th in _random_encounters(rng, 150, omega_scale=6.0):
        p = entry_position(u - v, b)
        dv = u - v
        t1 = disk_window(p, dv, 0.5)[1]
        d0, _ = signed_distance(p, dv, th, om, 0.0)
        side = 1.0 if float(d0) > 0 else -1.0
        tk, status = first_contact(p[0], p[1], dv[0], dv[1], th, om, side, 0.0, t1, 0.5, CONTACT_EPS)
        assert status != 2
        tr = first_contact_scan(p, dv, th, om, side, 0.0, t1, grid=40_001)
        if tr is None:
            assert status == 0, f"search found a contact at {tk} that the scan does not see"
            none += 1
            continue
        assert status == 1 and abs(tk - tr) < 1e-6, (tk, tr)
        d, lam = signed_distance(p, dv, th, om, tk)
        assert abs(float(d)) < 1e-10 and abs(float(lam)) <= 0.5 + 1e-9
        found += 1
    assert found > 30 and none > 30


@pytest.mark.parametrize("arrivals", [None, dsmc.Arrivals(1.5, 0.9, 0.6, 0.3)])
def test_run_chunk_follows_the_plain_reference_on_the_same_random_numbers(arrivals):
    """Encounter by encounter (one collision per kernel call), the kernel's thinning,
    entries and contacts follow the plain reference drawing the same xoshiro stream:
    same needle state, clock, time integrals, counters and generator state; for the
    equilibrium bath and for the fed rung's two arrival processes (each drawn, the earlier
    entry kept; here 36 of the 126 entries come from the returning process).

    The needle's path is chaotic: a difference of one rounding error in a contact time
    grows by a CPU-dependent factor along it. So each step starts the reference from the
    kernel's state, and the tolerances bound what one encounter amplifies."""
    from needlebath._rng import seed_states
    from needlebath.reference.encounter import EncounterReference

    scene = Scene(0.7, density=0.5)
    vc = 0.01
    p = np.zeros(E.PARAM_SIZE)
    p[K.P_N], p[K.P_M], p[K.P_I], p[K.P_ALPHA], p[K.P_T] = 0.5, 1.0, 1 / 12, 0.7, 1.0
    p[K.P_H] = 1e300  # one time bin: the blocking grid is not exercised here
    p[E.P_VC], p[E.P_BUDGET] = vc, 10**5
    rates = (1.0, 1.0, 0.0, 1.0) if arrivals is None else dsmc.arrivals.at_rest(arrivals).kernel_rates()
    p[E.P_FRESH_N], p[E.P_FRESH_SD], p[E.P_RETURN_N], p[E.P_RETURN_SD] = rates
    processes = None if arrivals is None else [(scene.density * rates[2], arrivals.returning_temperature),
                                               (scene.density * rates[0], arrivals.fresh_temperature)]
    st = np.zeros(K.STATE_SIZE)
    st[K.S_VX], st[K.S_VY], st[K.S_OMEGA] = 0.3, -1.1, 2.5
    rng = seed_states(13, 1)[0].copy()
    ref = EncounterReference(scene.density, 1.0, 1 / 12, 0.7, 1.0, vc, st[:2], st[K.S_OMEGA], rng.copy(),
                             arrivals=processes)
    arrays = K.new_arrays(1)
    tal = E.new_tally()
    acc = arrays[0]
    for _ in range(80):
        assert E.run_chunk(st, rng, p, *arrays, tal, 1, math.inf) >= 1  # one encounter with a collision
        ref.next_collision()
        np.testing.assert_allclose([st[K.S_VX], st[K.S_VY], st[K.S_OMEGA]], [*ref.v, ref.omega],
                                   rtol=0, atol=1e-8)
        assert abs(st[K.S_TIME] - ref.time) < 1e-9 * max(1.0, ref.time)
        assert abs(st[K.S_THETA] - ref.theta0) < 1e-12
        assert abs(acc[K.A_ET] - ref.sum_et) < 1e-8 * ref.sum_et and abs(acc[K.A_ER] - ref.sum_er) < 1e-8 * ref.sum_er
        assert [int(w) for w in rng] == ref.rng.s  # the same random numbers were drawn
        # restart the reference from the kernel's state: no difference is carried on
        ref.v, ref.omega = np.array([st[K.S_VX], st[K.S_VY]]), float(st[K.S_OMEGA])
        ref.time, ref.sum_et, ref.sum_er = float(st[K.S_TIME]), float(acc[K.A_ET]), float(acc[K.A_ER])
    assert (tal[E.X_ENTRIES], tal[E.X_HIT], tal[E.X_COLL], tal[E.X_RECOLL], tal[E.X_HOPS], tal[E.X_CONTACTS]) == \
        (ref.entries, ref.hits, ref.collisions, ref.recollisions, ref.hops, ref.contacts)
    assert ref.recollisions > 0 and ref.entries > 80  # recollisions and misses were exercised


# --- operator-level physics -------------------------------------------------------------

def test_non_turning_needle_gives_the_contact_operators_answer():
    """I = 1e4: the needle does not turn during an encounter, so there are no
    recollisions and the encounter operator is the contact operator; gamma_T of both
    equals the disk-tracer value (1 + alpha) M / (2M + (1 - alpha) m) = 0.6 at alpha = 0.5,
    M = m (docs/physics.md "Theory", k -> 0). n L^2 = 1e-4, so that the contact operator's needle turns
    ~70 rad between collisions (its orientation is isotropic, as the encounter's is)."""
    scene = Scene(0.5, inertia=1e4, density=1e-4)
    enc = dsmc.run(scene, 2 * 10**6, replicas=8, seed=3, operator="encounter", workers=2)
    con = dsmc.run(scene, 2 * 10**6, replicas=8, seed=4, operator="contact", workers=2)
    # (a few grazing recontacts remain: the needle still turns ~1e-4 rad in an encounter;
    # measured 1.4e-5 recollisions per collision, seed 3)
    assert enc.recollision_fraction.value < 1e-4 and enc.contacts_per_encounter.value < 1.0 + 1e-4
    err = math.hypot(enc.gamma_T.error, con.gamma_T.error)
    assert err < 1.5e-3
    _check_within(enc.gamma_T.value, con.gamma_T.value, err, what="encounter vs contact")   # k = 4
    _check_within(enc.gamma_T.value, 0.6, enc.gamma_T.error, what="encounter vs disk tracer")  # k = 4


# --- API, inputs, bookkeeping ------------------------------------------------------------

def test_result_fields_json_and_provenance():
    from needlebath._contact import DEFAULT_SNAP_SPEED

    r = dsmc.run(Scene(0.5), 20_000, replicas=2, seed=1, operator="encounter", workers=1)
    d = r.to_dict()
    # the budget counts collisions; a replica finishes the encounter that reaches its share
    assert d["operator"] == "encounter" and 20_000 <= d["collisions"] == r.cost.collisions < 20_100
    assert r.cost.encounters < r.cost.collisions < r.cost.events and r.cost.hops == 0
    for name in ("contacts_per_encounter", "recollision_fraction", "hops_per_collision", "slides_per_collision",
                 "miss_fraction", "encounter_time", "overlap_density"):
        assert math.isfinite(d[name]) and math.isfinite(d[name + "_err"]), name
    assert d["collisions_per_second"] > 0 and d["capped_encounters"] == 0
    params = dict(r.provenance.parameters)
    assert d["collapse"] == "slide" == params["collapse"]  # the exact sliding phase by default
    assert d["snap_speed"] == DEFAULT_SNAP_SPEED == params["snap_speed"] and d["collapse_speed"] == 0.0
    assert d["hops_per_collision"] == 0.0 < d["slides_per_collision"]
    assert dict(r.provenance.parameters)["operator"] == "encounter"
    # an entry misses about a third of the time; every encounter with a contact has >= 1
    assert 0.2 < r.miss_fraction.value < 0.6 and r.contacts_per_encounter.value >= 1.0
    assert r.entries > r.cost.encounters
    # Little's law n* = 1 / (c tau_e), with the entry rate per unit density c = L E|u - V| of
    # the equilibrium flux, not the run's own count of entries: for a Gaussian needle at
    # gamma_T and bath points at T/m the relative velocity is Gaussian, E|u - V| =
    # sqrt(pi/2) sqrt(T/m + gamma_T T/M) (L = M = m = T = 1); allowance k = 4 and 1 % for the
    # needle's departure from the Gaussian
    flux = math.sqrt(math.pi / 2) * math.sqrt(1.0 + r.gamma_T.value)
    little = 1.0 / (flux * r.encounter_time.value)
    assert abs(r.overlap_density.value - little) <= 4 * r.overlap_density.error + 0.01 * little  # k = 4
    c = dsmc.run(Scene(0.5), 20_000, replicas=2, seed=1, workers=1)
    assert c.to_dict()["operator"] == "contact" and type(c) is dsmc.DSMCResult


def test_same_seed_same_result_whatever_the_workers():
    kw = dict(replicas=3, seed=5, operator="encounter")
    a = dsmc.run(Scene(0.3, density=0.2), 30_000, workers=1, **kw)
    b = dsmc.run(Scene(0.3, density=0.2), 30_000, workers=2, **kw)
    assert a.gamma_T == b.gamma_T and a.gamma_R == b.gamma_R
    assert a.recollision_fraction == b.recollision_fraction and a.entries == b.entries


def test_the_contact_budget_caps_an_encounter_and_is_reported():
    r = dsmc.run(Scene(0.2), 20_000, replicas=2, seed=2, operator="encounter", workers=1, contact_budget=3)
    assert r.capped_encounters > 0
    assert any("contact budget" in w for w in r.warnings)
    assert r.contacts_per_encounter.value <= 3.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(operator="encounter", rate="frozen"), "rate='frozen'"),
    (dict(operator="collision"), "operator must be one of"),
    (dict(collapse_speed=0.01), "operator='encounter' only"),
    (dict(contact_budget=10), "operator='encounter' only"),
    (dict(operator="encounter", collapse_speed=0.0), "collapse_speed must be > 0"),
    (dict(operator="encounter", collapse_speed=-1.0), "collapse_speed"),
    (dict(operator="encounter", contact_budget=0), "contact_budget"),
])
def test_bad_options_are_refused_in_one_line(kwargs, match):
    for call in (lambda: dsmc.run(Scene(0.5), 1000, **kwargs),
                 lambda: dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 1.0], replicas=2, **kwargs)):
        with pytest.raises(InputError, match=match) as info:
            call()
        assert "\n" not in str(info.value)


def test_cli_encounter_json_and_frozen_refusal(capsys):
    import json

    from needlebath.cli import main

    assert main(["dsmc", "--operator", "encounter", "--alpha", "0.5", "--collisions", "2e4", "--replicas", "2",
                 "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["operator"] == "encounter" and d["collisions"] == 20_000
    for name in ("collisions_per_second", "contacts_per_encounter", "recollision_fraction", "hops_per_collision",
                 "miss_fraction", "encounter_time", "overlap_density", "capped_encounters"):
        assert name in d, name
    assert main(["dsmc", "--operator", "encounter", "--collisions", "2e4", "--replicas", "2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "encounter operator" in out and "recollision fraction" in out and "overlap density" in out
    assert main(["dsmc", "--operator", "encounter", "--rate", "frozen", "--collisions", "1e3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "frozen" in err


def test_relax_with_the_encounter_operator_reaches_its_stationary_state():
    """From a hot start the ensemble relaxes to the operator's own stationary gammas (not
    the contact operator's: at alpha = 0.5 gamma_R differs by ~8 %)."""
    scene = Scene(0.5)
    rel = dsmc.relax(scene, 2.0, 2.0, [0.0, 60.0], replicas=2000, seed=3, operator="encounter", workers=2)
    st = dsmc.run(scene, 10**6, replicas=8, seed=4, operator="encounter", workers=2)
    assert rel.operator == "encounter" and rel.to_dict()["operator"] == "encounter"
    assert rel.gamma_T[0] == pytest.approx(2.0, rel=0.1)
    for q in ("gamma_T", "gamma_R"):
        value, err = getattr(rel, q)[-1], getattr(rel, q + "_err")[-1]
        _check_within(value, getattr(st, q).value, math.hypot(err, getattr(st, q).error), what=q)  # k = 4


# --- the MD converges to the encounter limit ----------------------------------------------

def _md_vs_encounter(alpha, density, md_collisions, enc_collisions, seed):
    from needlebath import explicit_md

    scene = Scene(alpha, density=density)
    md = explicit_md.run(scene, md_collisions, replicas=16, seed=seed, workers=2)
    # the MD's own collapse model (hops at its v_c): its n -> 0 limit, counters of the same meaning
    enc = dsmc.run(scene, enc_collisions, replicas=16, seed=seed + 1, operator="encounter", workers=2,
                   collapse="hops")
    out = {}
    for q in ("gamma_T", "gamma_R"):
        a, b = getattr(md, q), getattr(enc, q)
        out[q] = (a.value - b.value, math.hypot(a.error, b.error), b.value)
    return out, md, enc


def test_md_at_low_density_agrees_with_the_encounter_limit():
    """alpha = 0.5, M = m, n L^2 = 0.03 (the dilute MD; the contact operator is ~8 % off in
    gamma_R here): MD and encounter agree within k = 4 combined error bars of at most
    0.3 % (so a 1 % departure is >= 3.3 sigma), and to better than 1 %. About 1 CPU minute."""
    out, md, enc = _md_vs_encounter(0.5, 0.03, 2 * 10**6, 6 * 10**6, seed=31)
    for q, (diff, err, ref) in out.items():
        assert err < 3e-3 * ref, f"{q}: combined error {err / ref:.2%} too large for a 1 % test"
        assert abs(diff) <= K_SIGMA * err, f"{q}: MD - encounter = {diff:+.5f} = {diff / err:+.1f} sigma (k = 4)"
        assert abs(diff) < 0.01 * ref
    # the MD's counters have the encounter's meaning (same definitions): within 2 %
    assert md.recollision_fraction.value == pytest.approx(enc.recollision_fraction.value, rel=0.02)
    assert md.hops_per_collision.value == pytest.approx(enc.hops_per_collision.value, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_slow_md_at_n_003_agrees_with_the_encounter_limit(alpha):
    """M = m, n L^2 = 0.03: MD and encounter within k = 4 (MD 3e6 collisions)."""
    out, md, enc = _md_vs_encounter(alpha, 0.03, 3 * 10**6, 2 * 10**7, seed=51)
    for q, (diff, err, ref) in out.items():
        assert err < 2.5e-3 * ref
        assert abs(diff) <= K_SIGMA * err, f"{q}: MD - encounter = {diff:+.5f} = {diff / err:+.1f} sigma (k = 4)"


@pytest.mark.slow
@pytest.mark.parametrize("alpha, q, densities", [(0.5, "gamma_R", (1.0, 0.3, 0.03)),
                                                 (0.9, "gamma_T", (1.0, 0.03))])
def test_slow_md_departure_from_the_encounter_limit_shrinks_with_density(alpha, q, densities):
    """M = m: the MD departs from the dilute limit by many error bars at n L^2 = 1
    (depletion, a cold neighbourhood, overlapping encounters; measured -6 % in gamma_R at
    alpha = 0.5, -1.1 % in gamma_T at alpha = 0.9), by less at each lower density, and
    agrees within k = 4 at 0.03."""
    from needlebath import explicit_md

    enc = dsmc.run(Scene(alpha), 2 * 10**7, replicas=16, seed=61, operator="encounter", workers=2)
    dev = {}
    for n in densities:
        md = explicit_md.run(Scene(alpha, density=n), 1_500_000, replicas=16, seed=62, workers=2)
        a, b = getattr(md, q), getattr(enc, q)
        dev[n] = (a.value - b.value, math.hypot(a.error, b.error))
    assert abs(dev[1.0][0]) > K_SIGMA * dev[1.0][1], dev          # a real departure at n L^2 = 1
    for hi, lo in zip(densities, densities[1:]):
        # shrinks by more than k = 4 combined error bars of the two differences
        assert abs(dev[lo][0]) < abs(dev[hi][0]) - K_SIGMA * math.hypot(dev[lo][1], dev[hi][1]) or \
            (lo == 0.03 and abs(dev[lo][0]) < abs(dev[hi][0])), dev
    assert abs(dev[0.03][0]) <= K_SIGMA * dev[0.03][1], dev       # k = 4


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.5, 0.2])
def test_slow_collapse_speed_has_no_effect_from_0_04_to_0_0025(alpha):
    """The v_c regularisation's bias is below the error bars (measured < 0.15 %), while
    the hops of sustained contacts grow like 1/v_c (they converge to sliding)."""
    runs = {vc: dsmc.run(Scene(alpha), 4 * 10**6, replicas=16, seed=71, operator="encounter", workers=2,
                         collapse_speed=vc) for vc in (0.04, 0.0025)}
    a, b = runs[0.04], runs[0.0025]
    for q in ("gamma_T", "gamma_R"):
        x, y = getattr(a, q), getattr(b, q)
        _check_within(x.value, y.value, math.hypot(x.error, y.error), what=q)   # k = 4
    assert b.hops_per_collision.value > 8 * a.hops_per_collision.value
    assert a.capped_encounters == b.capped_encounters == 0
