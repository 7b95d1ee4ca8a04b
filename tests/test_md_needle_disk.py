"""The needle-disk bath, the MD's implicit far bath (explicit_md._bath_implicit): the backward
check of a fresh entry against a plain time-stepping replay of the same rules on random
histories, the fresh-entry draw (needlebath._arrivals) against the encounter operator's
and against its distribution, self-consistency of the tracked set, the counters of every
mode, growth of the slots, and the cost's independence of the window."""

import math

import numpy as np
import pytest
from scipy import stats

from needlebath import explicit_md
from needlebath._arrivals import entry_point, mean_speed, next_entry
from needlebath.explicit_md import _bath_implicit
from needlebath.explicit_md import _layout
from needlebath.explicit_md import plan as md
from needlebath.explicit_md import Replica
from needlebath.scene import InputError, Scene

from helpers import rings


# ---- the backward check against a plain replay ---------------------------------------------
def _history(rng, n_flights, hb):
    """A needle history with the MD's window rule: flights (T0, X, Y, VX, VY, TH, OM) and
    windows (cx, cy, T0), absolute, oldest first, the window re-centred on the needle when
    the needle leaves the square |X - c|_inf <= hb / 2 (exactly, within each flight)."""
    w = hb / 2
    flights, windows = [], [(0.0, 0.0, 0.0)]
    t, x, y, th = 0.0, 0.0, 0.0, rng.uniform(0, 2 * math.pi)
    for _ in range(n_flights):
        vx, vy = rng.normal(0, 0.8, 2)
        om = rng.normal(0, 2.5)
        flights.append((t, x, y, vx, vy, th, om))
        dur = rng.exponential(0.8)
        tau = 0.0
        while True:  # re-centrings inside the flight
            cx, cy = windows[-1][:2]
            px, py = x + vx * tau - cx, y + vy * tau - cy
            ex = min((w - p) / v if v > 0 else (-w - p) / v if v < 0 else math.inf
                     for p, v in ((px, vx), (py, vy)))
            if tau + ex >= dur:
                break
            tau += ex
            windows.append((x + vx * tau, y + vy * tau, t + tau))
        t, x, y, th = t + dur, x + vx * dur, y + vy * dur, th + om * dur
    return flights, windows, t


def _needle(flights, tau):
    j = max(k for k, f in enumerate(flights) if f[0] <= tau)
    T0, x, y, vx, vy, th, om = flights[j]
    return x + vx * (tau - T0), y + vy * (tau - T0), th + om * (tau - T0)


def plain_check(x, y, ux, uy, t, flights, windows, hb, dt):
    """Plain replay on a time grid of step dt: the emission time (the line, stepped back
    from t, leaves the window current at each time, or at a window's start was outside
    the previous window), then forward from there whether the line's sign of d changes
    while it is inside the needle's disk (a contact). Returns (t_e, touched)."""
    starts = [wd[2] for wd in windows]

    def win(tau):
        return max(k for k, s in enumerate(starts) if s <= tau)

    def inside(k, tau):
        cx, cy, _ = windows[k]
        return abs(x + ux * (tau - t) - cx) < hb and abs(y + uy * (tau - t) - cy) < hb

    tau, k, te = t, win(t), 0.0
    while tau > 0.0:
        nxt = max(tau - dt, 0.0)
        kn = win(nxt)
        if kn < k:
            sk = starts[k]
            if not inside(kn, sk):
                te = sk
                break
            k = kn
        if not inside(k, nxt):
            te = nxt
            break
        tau = nxt
    side, was_in = 0.0, False
    for tau in np.arange(te, t, dt):
        xn, yn, th = _needle(flights, tau)
        rx, ry = x + ux * (tau - t) - xn, y + uy * (tau - t) - yn
        d = ry * math.cos(th) - rx * math.sin(th)
        now_in = rx * rx + ry * ry < 0.25
        if now_in and not was_in:
            side = 1.0 if d > 0 else -1.0
        elif now_in and side * d < 0:
            return te, True
        was_in = now_in
    return te, False


def _kernel_arrays(flights, windows, t, origin, shift):
    fs = np.zeros(_layout.NFS)
    fs[_layout.S_ORIGIN] = origin
    fs[_layout.S_SHIFTX], fs[_layout.S_SHIFTY] = shift
    fp = np.zeros(_layout.NFP)
    fp[_layout.P_HALF] = 0.5
    fp[_layout.P_EPS] = 1e-12
    cnt = np.zeros(_layout.NCNT, dtype=np.int64)
    ep = np.zeros((_layout.EPOCHS, _layout.NEP))
    fl = np.zeros((_layout.FLIGHTS, _layout.NFL))
    for k, (cx, cy, T0) in enumerate(windows):
        ep[k, [_layout.EP_X, _layout.EP_Y, _layout.EP_T0]] = cx, cy, T0
    cnt[_layout.C_NEPOCH] = len(windows)
    g = np.zeros(_layout.NFS)  # the needle's state at each flight's start, pushed as the loop does
    for T0, x, y, vx, vy, th, om in flights:
        g[[_layout.S_X, _layout.S_Y, _layout.S_VX, _layout.S_VY, _layout.S_TH, _layout.S_OM]] = x, y, vx, vy, th, om
        _bath_implicit.push_flight(T0, g, cnt, fl)
    return fs, fp, cnt, ep, fl


@pytest.mark.parametrize("current, seed", [(False, 11), (True, 12)])
def test_backward_check_matches_plain_replay(current, seed):
    """line_touched (emission time from the ring of windows, first-contact search over the
    ring of flights, passages across flights) agrees with the plain replay on random
    histories (3-40 flights, 5 L windows) and random lines: fresh entries on the rim
    (``current`` False: the current flight is not examined) and points around the needle
    (``current`` True, the bath profile's Monte Carlo). The replay's time step (2e-3)
    decides grazing lines: at most 1.5 % may differ; the emission times agree within the
    step; both answers must be common."""
    rng = np.random.default_rng(seed)
    hb = 2.5
    n_cases, mismatch, touched, emitted_late = 300, 0, 0, 0
    for _ in range(n_cases):
        flights, windows, t = _history(rng, int(rng.integers(3, 40)), hb)
        t = flights[-1][0] + rng.uniform(0.0, 1.0) * (t - flights[-1][0])
        windows = [wd for wd in windows if wd[2] <= t]
        xn, yn, th = _needle(flights, t)
        vx, vy = flights[-1][3:5]
        ux, uy = rng.normal(0, 1, 2) * rng.choice([0.15, 1.0])
        if current:
            r, ph = rng.uniform(0.5, hb / 2), rng.uniform(0, 2 * math.pi)  # inside the window
            x, y = xn + r * math.cos(ph), yn + r * math.sin(ph)
        else:
            ex, ey = entry_point(ux - vx, uy - vy, rng.uniform(-0.5, 0.5), 0.5)
            x, y = xn + ex, yn + ey
        origin = float(rng.uniform(0, 1e3))
        shift = windows[-1][:2]
        fs, fp, cnt, ep, fl = _kernel_arrays(flights, windows, t, origin, shift)
        fp[_layout.P_HALFBOX] = hb
        # the rings hold absolute times: the history's plus the origin
        ep[: len(windows), _layout.EP_T0] += origin
        fl[: len(flights), _layout.FL_T0] += origin
        got, examined, lookback, reach = _bath_implicit.line_touched(x - shift[0], y - shift[1], ux, uy, t, current,
                                                  fs, fp, np.zeros(_layout.NACC), cnt, ep, fl)
        te, lb = _bath_implicit.emission_time(x, y, ux, uy, t + origin, cnt, ep, hb)
        te_ref, ref = plain_check(x, y, ux, uy, t, flights, windows, hb, 2e-3)
        assert not lookback and not lb
        assert abs(te - origin - te_ref) <= 2.5e-3, (te - origin, te_ref)
        mismatch += got != ref
        touched += ref
        emitted_late += te_ref > 0
    assert mismatch <= 0.015 * n_cases, mismatch
    assert 0.1 * n_cases < touched < 0.9 * n_cases, touched
    assert emitted_late > 0.3 * n_cases  # the window's rule matters in most cases


def test_lookback_is_flagged_when_the_ring_is_too_short():
    """A line whose emission lies before the oldest flight kept is accepted and flagged."""
    flights = [(float(k), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) for k in range(_layout.FLIGHTS + 5)]
    windows = [(0.0, 0.0, 0.0)]
    t = _layout.FLIGHTS + 5.5
    fs, fp, cnt, ep, fl = _kernel_arrays(flights, windows, t, 0.0, (0.0, 0.0))
    fp[_layout.P_HALFBOX] = 10.0
    # a point at rest next to the (resting) needle: emitted at t = 0
    got, examined, lookback, reach = _bath_implicit.line_touched(0.0, 0.7, 0.0, 0.0, t, True, fs, fp, np.zeros(_layout.NACC),
                                              cnt, ep, fl)
    assert lookback and not got
    assert examined < 2 * _layout.FLIGHTS // _layout.FBLOCK  # the blocks far from the line are skipped whole


def _hop_scene_run():
    # alpha = 0, n L^2 = 3: ~30 hops (flights) a collision; the ring fixed at 16384 flights
    # left 38 of this run's fresh entries unchecked
    return explicit_md.run(Scene(0.0, density=3.0), 3000, replicas=1, seed=2, bath=False)


def test_the_ring_of_flights_covers_every_backward_check(monkeypatch):
    """The ring of flights grows to the time the backward checks need: at a scene of many
    hops a run has no unchecked entry (lookback_overflows 0), its ring has grown past the
    16384 flights it starts with, and a run whose ring starts at 64 flights (doubling
    ~13 times) is the same run, gamma values bit for bit (the ring's size never changes
    the dynamics when no check overflows)."""
    big = _hop_scene_run()
    assert big.diagnostics["lookback_overflows"] == 0
    assert max(big.diagnostics["flight_ring_sizes"]) > _layout.FLIGHTS
    monkeypatch.setattr(_layout, "FLIGHTS", 64)
    small = _hop_scene_run()
    assert small.diagnostics["lookback_overflows"] == 0
    assert min(small.diagnostics["flight_ring_sizes"]) > 64
    assert (small.gamma_T.value, small.gamma_R.value) == (big.gamma_T.value, big.gamma_R.value)
    assert small.diagnostics["events_per_collision"] == big.diagnostics["events_per_collision"]


# ---- the fresh-entry draw -----------------------------------------------------------------
def test_fresh_entry_draw_is_the_encounter_operators():
    """The MD's needle-disk bath and the encounter operator draw their entries from one
    function, needlebath._arrivals.next_entry, so both rungs sample one arrival process (its
    rate and law: the next test)."""
    from needlebath.dsmc import encounter as E

    assert E.next_entry is next_entry
    assert not hasattr(E, "_next_entry") and not hasattr(E, "_entry_candidate")


def test_fresh_entry_rate_and_velocity_distribution():
    """Entries into the disk of a needle moving at V: rate n L E|u - V| (mean wait, k = 4),
    and the entering point's velocity has density ~ |u - V| phi(u) (its x component against
    that law's CDF by quadrature, KS; a plain Maxwellian is rejected)."""
    import numba

    @numba.njit
    def draws(n, vx, vy, dens, sd, rng):
        out = np.empty((n, 3))
        for k in range(n):
            w, ux, uy, c = next_entry(vx, vy, dens, sd, mean_speed(sd), rng)
            out[k, 0] = w
            out[k, 1] = ux
            out[k, 2] = uy
        return out

    vx, vy, dens, sd = 1.2, -0.3, 0.4, 0.8
    d = draws(40000, vx, vy, dens, sd, np.array([9, 8, 7, 6], dtype=np.uint64))
    g = np.random.default_rng(0).normal(0, sd, (400000, 2))
    w = np.hypot(g[:, 0] - vx, g[:, 1] - vy)
    rate = dens * w.mean()
    mean_wait = d[:, 0].mean()
    assert abs(mean_wait * rate - 1) <= 4 / math.sqrt(len(d)) + 4 * w.std() / w.mean() / math.sqrt(len(w))  # k = 4
    # the x component's law: weight |u - V| over the Maxwellian sample
    xs = np.sort(g[:, 0])
    order = np.argsort(g[:, 0])
    cdf = np.cumsum(w[order]) / w.sum()
    p = stats.kstest(d[:, 1], lambda q: np.interp(q, xs, cdf)).pvalue
    assert p > 1e-3
    assert stats.kstest(d[:, 1], stats.norm(0, sd).cdf).pvalue < 1e-6


# ---- the dynamics -------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [1, 2])
def test_every_untouched_tracked_point_is_present(seed):
    """Self-consistency of the event loop with the backward check: a tracked point that has
    not touched the needle since its emission is on its own straight line, and the check
    of that line (the current flight included) must say 'untouched', as long as the rings
    hold its whole history."""
    rep = Replica(Scene(0.7, density=1.0), 10.0, "thermal", np.random.SeedSequence(seed), 0.01,
                  far_bath="implicit")
    checked = 0
    while rep.cnt[_layout.C_NFLIGHT] < _layout.FLIGHTS - 10 and checked < 2000:
        rep.advance(3)
        t = rep.fs[_layout.S_T]
        for i in np.flatnonzero(rep.point_tables.ints[:, _layout.KIND] != _layout.FREE):
            if rep.point_tables.ints[i, _layout.HIT]:
                continue
            assert rep.point_tables.ints[i, _layout.IND] == 1  # untouched points are tracked only inside the disk
            dt = t - rep.point_tables.floats[i, _layout.PT]
            x = rep.point_tables.floats[i, _layout.PX] + rep.point_tables.floats[i, _layout.PVX] * dt
            y = rep.point_tables.floats[i, _layout.PY] + rep.point_tables.floats[i, _layout.PVY] * dt
            got, examined, lookback, reach = _bath_implicit.line_touched(x, y, rep.point_tables.floats[i, _layout.PVX], rep.point_tables.floats[i, _layout.PVY], t, True,
                                                      rep.fs, rep.fp, rep.acc, rep.cnt, rep.disk.epochs,
                                                      rep.disk.flights)
            assert not got, i
            checked += 1
    assert checked > 300
    assert rep.acc[_layout.A_ANOM] == 0 and rep.acc[_layout.A_LOOKBACK] == 0


def test_counters_of_every_mode_agree_between_the_modes():
    """The same model in both far-bath modes: per unit time, fresh and returning entries
    into the needle's disk, encounters (passages with a contact), overlapped passages, and
    the fresh entries' mean kinetic energy agree between the explicit 20 L window and the
    needle-disk bath within k = 4 combined error bars (8 replicas each, alpha = 0.5,
    n L^2 = 0.5). Encounters <= passages, and the passages are the entries. The explicit
    window is 40 L: it holds a fixed number of points, and the slow scattered points it
    keeps until its walls deplete the rest of it; in 20 L the fresh entries and the points
    inside at an entry are ~1 % and ~1.7 % fewer than in 40 L or in the needle-disk bath
    (0.7653(14) and 0.5104(21) against 0.7668(39), 0.5189(45) and 0.7723(22), 0.5187(29))."""
    s = Scene(0.5, density=0.5)
    out = {}
    for mode, box in (("explicit", 40.0), ("implicit", 20.0)):
        vals = []
        for k in range(8):
            rep = Replica(s, box, "thermal", np.random.SeedSequence([7, k]), 0.01, far_bath=mode)
            rep.advance(3000)
            rep.reset_statistics()
            rep.advance(12000)
            a = rep.acc
            T = a[_layout.A_TIME]
            fresh = a[_layout.A_ENTER] - a[_layout.A_ENTER_RET]
            assert a[_layout.A_ENCOUNTERS] <= a[_layout.A_PASSAGES] <= a[_layout.A_ENTER] + 10
            assert abs(a[_layout.A_PASSAGES] - a[_layout.A_ENTER]) <= 10
            vals.append([fresh / T, a[_layout.A_ENTER_RET] / T, a[_layout.A_ENCOUNTERS] / T,
                         a[_layout.A_OVERLAPPED] / T, a[_layout.A_EKIN_FRESH] / fresh, a[_layout.A_INSIDE] / a[_layout.A_ENTER]])
        v = np.array(vals)
        out[mode] = v.mean(0), v.std(0, ddof=1) / math.sqrt(len(v))
    (me, ee), (mi, ei) = out["explicit"], out["implicit"]
    assert np.all(np.abs(me - mi) <= 4 * np.hypot(ee, ei)), (me, mi, ee, ei)  # k = 4
    assert np.all(ee / me < 0.03)  # the comparison has teeth


def test_growing_the_slots_leaves_the_trajectory_unchanged():
    """Doubling the slot arrays mid-run (heap rebuilt) gives the same run, bit for bit."""
    s = Scene(0.6, density=1.0)
    a = Replica(s, 10.0, "thermal", np.random.SeedSequence(3), 0.01, far_bath="implicit")
    b = Replica(s, 10.0, "thermal", np.random.SeedSequence(3), 0.01, far_bath="implicit")
    a.advance(300)
    b.advance(300)
    b._grow()
    b._grow()
    a.advance(2000)
    b.advance(2000)
    assert b.point_tables.floats.shape[0] == 4 * a.point_tables.floats.shape[0]
    assert np.array_equal(a.acc, b.acc)
    assert a.needle_state() == b.needle_state()


def test_live_list_holds_exactly_the_tracked_slots():
    """The list of live slots (the O(N) passes visit only these) is the set of slots with
    a tracked point, each recorded at its position, after a run with deletions and growth;
    the points inside the disk are counted."""
    rep = Replica(Scene(0.6, density=1.0), 10.0, "thermal", np.random.SeedSequence(8), 0.01,
                  far_bath="implicit")
    for k in range(6):
        rep.advance(500)
        if k == 2:
            rep._grow()
        nl = rep.cnt[_layout.C_NLIVE]
        live = rep.disk.slots[:nl, _layout.F_LIVE]
        assert sorted(live) == sorted(np.flatnonzero(rep.point_tables.ints[:, _layout.KIND] != _layout.FREE))
        assert np.array_equal(rep.disk.slots[live, _layout.F_LPOS], np.arange(nl))
        free = np.flatnonzero(rep.point_tables.ints[:, _layout.KIND] == _layout.FREE)
        assert np.all(rep.disk.slots[free, _layout.F_LPOS] == -1)
        assert rep.cnt[_layout.C_NFREE] + nl == rep.point_tables.floats.shape[0]
        assert rep.cnt[_layout.C_NIN] == int(rep.point_tables.ints[live, _layout.IND].sum())


def test_cost_per_collision_does_not_grow_with_the_box():
    """The work per collision hardly depends on the window in the implicit mode (in the
    explicit mode it grows like the box side): point events other than wake-ups agree
    within 5 % between a 10 L and a 60 L window, and the block index of the flights keeps
    the backward check's flights per fresh entry within a factor 3 (without it 43 against
    5.5 at n L^2 = 1). The touched points live longer in the larger window (they are
    followed to its wall), so there are more of them to wake up: the wall-clock ratio is
    benchmarks/bench_md.py's."""
    s = Scene(0.9, density=1.0)
    ev, tr = {}, {}
    for box in (10.0, 60.0):
        rep = Replica(s, box, "thermal", np.random.SeedSequence(2), 0.01, far_bath="implicit")
        rep.advance(3000)
        a = rep.acc
        ev[box] = (a[_layout.A_EVENTS] - a[_layout.A_WAKES]) / a[_layout.A_COLL]
        tr[box] = a[_layout.A_TRACE] / a[_layout.A_FRESH]
    assert abs(ev[60.0] / ev[10.0] - 1) < 0.05
    assert tr[60.0] < 3 * tr[10.0]


@pytest.mark.parametrize("density, collisions", [(1.0, 150_000), (0.02, 60_000)])
def test_bath_around_an_elastic_needle_is_at_equilibrium(density, collisions):
    """alpha = 1: the bath has density n and temperature T in rings of width L/2 around the
    needle, r in [0.25, 2.25) L (k = 4 error bars, no allowance), tracked points and the
    Monte Carlo of the untracked lines together; the needle is at equipartition; the
    fresh entries arrive at the rate n L E|u - V| = n L sqrt(pi T (1/m + 1/M) / 2) of
    equipartition (k = 4: Poisson and the needle's own fluctuations, bounded by 1 %)."""
    s = Scene(1.0, density=density)
    r = explicit_md.run(s, collisions, replicas=8, seed=6, far_bath="implicit")
    b = r.bath
    d, de, T, Te = rings(b, [0.25, 0.75, 1.25, 1.75, 2.25])
    assert np.all(np.abs(d - 1) <= 4 * de)  # k = 4
    assert np.all(np.abs(T - 1) <= 4 * Te)  # k = 4
    assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
    assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
    assert r.diagnostics["anomalies"] == 0
    assert np.all(np.isnan(b.box_density))
    rate = r.diagnostics["fresh_entries_per_unit_time"]
    expected = density * math.sqrt(math.pi * 2.0 / 2.0)
    n_fresh = rate * r.diagnostics["simulated_time"]
    assert abs(rate / expected - 1) <= 4 / math.sqrt(n_fresh) + 0.01  # k = 4


def test_mode_switch_and_errors():
    s = Scene(0.8, density=0.5)
    r = explicit_md.run(s, 2000, replicas=2, seed=1)
    assert r.far_bath == md.DEFAULT_FAR_BATH and r.to_dict()["far_bath"] == md.DEFAULT_FAR_BATH
    assert dict(r.provenance.parameters)["far_bath"] == md.DEFAULT_FAR_BATH
    i = explicit_md.run(s, 2000, replicas=2, seed=1, far_bath="implicit", box=5.0)
    assert i.far_bath == "implicit" and dict(i.provenance.parameters)["far_bath"] == "implicit"
    e = explicit_md.run(s, 2000, replicas=2, seed=1, far_bath="explicit")
    assert e.far_bath == "explicit" and dict(e.provenance.parameters)["far_bath"] == "explicit"
    sp = explicit_md.run(Scene(1.0, density=0.5), 1000, replicas=2, walls="specular")
    assert sp.far_bath == "explicit"
    with pytest.raises(InputError, match="far_bath"):
        explicit_md.run(s, 1000, far_bath="lazy")
    with pytest.raises(InputError, match="implicit"):
        explicit_md.run(s, 1000, far_bath="implicit", walls="specular")
