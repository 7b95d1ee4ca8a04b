"""The implicit far bath of the MD (explicit_md._bath_implicit): backward rejection against a
plain time-stepping replay, self-consistency of the tracked set, injected flux (rate and
distribution), equilibrium inside R, growth of the slots, and the mode switch."""

import math

import numpy as np
import pytest
from scipy import stats

from needlebath import explicit_md
from needlebath.explicit_md import _bath_implicit as IB
from needlebath.explicit_md import _layout as L
from needlebath.explicit_md import plan as md
from needlebath.explicit_md import Replica
from needlebath.scene import InputError, Scene

FREE, INNER, ESC = 0, 1, 2


def replay_reference(x, y, vx, vy, t, epochs, R, hb, dt):
    """Plain time-stepping replay of the tracking rules along the straight line through
    (x, y) at time t: epochs = [(cx, cy, T0), ...] oldest first, current coordinates.
    Returns whether the line is tracked just before t."""
    state = FREE
    esc = (0.0, 0.0)
    for e, (cx, cy, T0) in enumerate(epochs):
        T1 = epochs[e + 1][2] if e + 1 < len(epochs) else t - 1e-7
        if T1 <= T0:
            break

        def at(tau):
            return x + vx * (tau - t), y + vy * (tau - t)

        px, py = at(T0)
        inside = (px - cx) ** 2 + (py - cy) ** 2 < R * R
        if e == 0 or state == FREE:
            state = INNER if inside else state
        elif state == INNER and not inside:
            state, esc = ESC, (cx, cy)
        elif state == ESC and inside:
            state = INNER
        for tau in np.arange(T0, T1, dt):
            px, py = at(tau)
            inside = (px - cx) ** 2 + (py - cy) ** 2 < R * R
            if state == FREE and inside:
                state = INNER
            elif state == INNER and not inside:
                state, esc = ESC, (cx, cy)
            elif state == ESC:
                if abs(px - esc[0]) > hb or abs(py - esc[1]) > hb:
                    state = FREE
                if inside:
                    state = INNER
    return state != FREE


def kernel_state(epochs, shift, origin, R, hb):
    fs = np.zeros(L.NFS)
    fs[L.S_ORIGIN] = origin
    fs[L.S_SHIFTX], fs[L.S_SHIFTY] = shift
    fp = np.zeros(L.NFP)
    fp[L.P_RIN] = R
    fp[L.P_HALFBOX] = hb
    ep = np.zeros((L.EPOCHS, L.NEP))
    cnt = np.zeros(L.NCNT, dtype=np.int64)
    for cx, cy, T0 in epochs:  # as the event loop's re-centrings write the ring
        fs[L.S_SHIFTX], fs[L.S_SHIFTY] = cx + shift[0], cy + shift[1]
        IB.push_epoch(T0 - origin, fs, cnt, ep)
    fs[L.S_SHIFTX], fs[L.S_SHIFTY] = shift
    assert fs[L.S_REACH] >= max(math.hypot(cx, cy) for cx, cy, _ in epochs) - 1e-12
    return fs, fp, ep, cnt


@pytest.mark.parametrize("n_cases, epochs_range, spacing, R, seed",
                         [(300, (2, 9), (0.3, 3.0), 2.4, 11),
                          # many epochs: several blocks of the scan's index
                          (100, (17, 60), (0.05, 0.6), 1.22, 12)])
def test_backward_rejection_matches_plain_replay(n_cases, epochs_range, spacing, R, seed):
    """tracked_before (pre-scan + event replay) agrees with a plain time-stepping replay of
    the same rules on random epoch histories and random candidates (grazing lines, where
    the time step decides, may differ: at most 1 %)."""
    rng = np.random.default_rng(seed)
    hb = 5.0
    mismatch, tracked = 0, 0
    for _ in range(n_cases):
        ne = int(rng.integers(*epochs_range))
        steps = rng.normal(0.0, 1.0 if ne < 10 else 0.4, (ne, 2))
        steps[0] = 0.0
        centres = np.cumsum(steps, axis=0)
        centres -= centres[-1]  # the current centre is the origin
        starts = np.concatenate([[0.0], np.cumsum(rng.uniform(*spacing, ne - 1))]) + 100.0
        t = starts[-1] + rng.uniform(0.0, 2.0)
        if rng.random() < 0.5:  # an injection at the boundary of R
            phi = rng.uniform(0, 2 * math.pi)
            ex, ey = math.cos(phi), math.sin(phi)
            vn = math.sqrt(-2 * math.log(rng.random()))
            vt = rng.normal()
            x, y, vx, vy = R * ex, R * ey, -vn * ex - vt * ey, -vn * ey + vt * ex
        else:  # a point placed in R
            r, ph = R * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
            x, y = r * math.cos(ph), r * math.sin(ph)
            vx, vy = rng.normal(0, 1, 2) * rng.choice([0.1, 1.0])
            t = starts[-1] + 1e-9 if rng.random() < 0.5 else t
        epochs = [(centres[k, 0], centres[k, 1], starts[k]) for k in range(ne)]
        shift = tuple(rng.normal(0, 50, 2))
        fs, fp, ep, cnt = kernel_state(epochs, shift, 40.0, R, hb)
        acc = np.zeros(L.NACC)
        got = IB.tracked_before(x, y, vx, vy, t - 40.0, fs, fp, acc, cnt, ep)
        ref = replay_reference(x, y, vx, vy, t, epochs, R, hb, 2e-3)
        mismatch += got != ref
        tracked += ref
    assert mismatch <= 0.01 * n_cases
    assert 0.1 * n_cases < tracked < 0.9 * n_cases  # the cases exercise both answers


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_straight_tracked_point_is_recognised_as_tracked(seed):
    """Self-consistency of the event loop with the rejection rule: every simulated point
    that has not hit the needle since it was created moved in a straight line, so the
    replay of its line must say 'tracked' (while the epoch buffer still holds the whole
    history)."""
    rep = Replica(Scene(0.7, density=1.0), 10.0, "thermal", np.random.SeedSequence(seed), 0.01,
                  far_bath="implicit")
    checked = 0
    while rep.cnt[L.C_NEPOCH] < L.EPOCHS - 2:
        rep.advance(4)
        t = rep.fs[L.S_T]
        for i in np.flatnonzero(rep.ipt[:, L.KIND] != L.FREE):
            if rep.ipt[i, L.HIT]:
                continue
            dt = t - rep.fpt[i, L.PT]
            x = rep.fpt[i, L.PX] + rep.fpt[i, L.PVX] * dt
            y = rep.fpt[i, L.PY] + rep.fpt[i, L.PVY] * dt
            assert IB.tracked_before(x, y, rep.fpt[i, L.PVX], rep.fpt[i, L.PVY], t, rep.fs, rep.fp,
                                     rep.acc, rep.cnt, rep.epochs), i
            checked += 1
    assert checked > 300
    assert rep.acc[L.A_ANOM] == 0


def test_injected_flux_rate_and_distribution():
    """Injection attempts at the boundary of R: a Poisson process of rate
    n 2 pi R_in sqrt(T / (2 pi m)) (count within k = 4 Poisson error bars over the run);
    normal component flux-weighted (Rayleigh), tangential N(0, T/m) (KS, fixed seed); a
    plain Maxwellian normal component is rejected."""
    m, T, n = 2.0, 1.5, 0.7
    rep = Replica(Scene(1.0, mass_ratio=m, density=n, temperature=T), 10.0, "thermal",
                  np.random.SeedSequence(4), 0.0, far_bath="implicit")
    rep.advance(4000)
    rate = n * 2 * math.pi * rep.fp[L.P_RIN] * math.sqrt(T / (2 * math.pi * m))
    expected = rate * rep.acc[L.A_TIME]
    count = rep.acc[L.A_INJ]
    assert abs(count - expected) <= 4 * math.sqrt(expected)  # k = 4
    k = int(rep.acc[L.A_REEMN])
    assert k >= 3000
    v = rep.reem[:k] / math.sqrt(T / m)
    assert stats.kstest(v[:, 0], stats.rayleigh.cdf).pvalue > 1e-3
    assert stats.kstest(v[:, 1], stats.norm.cdf).pvalue > 1e-3
    assert stats.kstest(v[:, 0], stats.halfnorm.cdf).pvalue < 1e-6


def _rings(profile, edges):
    from test_md_slow import _rebin

    h = profile.radii[1] - profile.radii[0]
    return _rebin(profile, np.round(np.asarray(edges) / h) * h)


def test_bath_inside_R_is_at_equilibrium_for_an_elastic_needle():
    """alpha = 1: the bath inside R (up to its edge) has density n and temperature T in
    rings of width L/2 around the needle, r in [0.25, 2.25) L (k = 4 error bars, no
    allowance: 1.2-2.2 %; the 20 annuli with 1 % allowance tolerated 2.6-6 %); the
    injected points, the fill at re-centrings and the rejections together keep R at
    equilibrium. 8 replicas x 18 750 collisions."""
    r = explicit_md.run(Scene(1.0, density=1.0), 150_000, replicas=8, seed=6, far_bath="implicit")
    b = r.bath
    d, de, T, Te = _rings(b, [0.25, 0.75, 1.25, 1.75, 2.25])
    assert np.all(np.abs(d - 1) <= 4 * de) and np.all(de < 0.006)  # k = 4
    assert np.all(np.abs(T - 1) <= 4 * Te) and np.all(Te < 0.006)  # k = 4
    assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
    assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
    assert r.diagnostics["anomalies"] == 0
    assert np.all(np.isnan(b.box_density))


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
    assert b.fpt.shape[0] == 4 * a.fpt.shape[0]
    assert np.array_equal(a.acc, b.acc)
    assert a.needle_state() == b.needle_state()


def test_cost_per_collision_does_not_grow_with_the_box():
    """Events per collision are the same in a 10 L and a 40 L window in the implicit mode
    (in the explicit mode they grow like the box side), within 5 %."""
    s = Scene(0.9, density=1.0)
    ev = {}
    for box in (10.0, 40.0):
        rep = Replica(s, box, "thermal", np.random.SeedSequence(2), 0.01, far_bath="implicit")
        rep.advance(3000)
        ev[box] = rep.acc[L.A_EVENTS] / rep.acc[L.A_COLL]
    assert abs(ev[40.0] / ev[10.0] - 1) < 0.05


def test_mode_switch_and_errors():
    s = Scene(0.8, density=0.5)
    r = explicit_md.run(s, 2000, replicas=2, seed=1)
    assert r.far_bath == md.DEFAULT_FAR_BATH and r.to_dict()["far_bath"] == md.DEFAULT_FAR_BATH
    assert dict(r.provenance.parameters)["far_bath"] == md.DEFAULT_FAR_BATH
    i = explicit_md.run(s, 2000, replicas=2, seed=1, far_bath="implicit")
    assert i.far_bath == "implicit" and dict(i.provenance.parameters)["far_bath"] == "implicit"
    e = explicit_md.run(s, 2000, replicas=2, seed=1, far_bath="explicit")
    assert e.far_bath == "explicit" and dict(e.provenance.parameters)["far_bath"] == "explicit"
    sp = explicit_md.run(Scene(1.0, density=0.5), 1000, replicas=2, walls="specular")
    assert sp.far_bath == "explicit"
    with pytest.raises(InputError, match="far_bath"):
        explicit_md.run(s, 1000, far_bath="lazy")
    with pytest.raises(InputError, match="implicit"):
        explicit_md.run(s, 1000, far_bath="implicit", walls="specular")


def test_confinement_disk_exit_time():
    """conf_time: the needle centre reaches |X| = W_c at the predicted time, and stays
    inside before it (plain sampling of the straight path), for random states in the disk."""
    rng = np.random.default_rng(5)
    fp = np.zeros(L.NFP)
    fp[L.P_WCONF] = w = 0.7
    for _ in range(500):
        fs = np.zeros(L.NFS)
        r, ph = w * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
        fs[L.S_X], fs[L.S_Y] = r * math.cos(ph), r * math.sin(ph)
        fs[L.S_VX], fs[L.S_VY] = rng.normal(0, 1, 2) * rng.choice([1e-3, 1.0, 30.0])
        fs[L.S_TN] = t0 = rng.uniform(0, 10)
        IB.conf_time(fs, fp)
        tau = fs[L.S_TCONF] - t0
        path = lambda s: math.hypot(fs[L.S_X] + fs[L.S_VX] * s, fs[L.S_Y] + fs[L.S_VY] * s)
        assert abs(path(tau) - w) < 1e-9
        assert all(path(s) <= w + 1e-12 for s in np.linspace(0, tau, 50))


def test_live_list_holds_exactly_the_tracked_slots():
    """The list of live slots (the O(N) passes visit only these) is the set of slots with
    a tracked point, each recorded at its position, after a run with deletions and growth."""
    rep = Replica(Scene(0.6, density=1.0), 10.0, "thermal", np.random.SeedSequence(8), 0.01,
                  far_bath="implicit")
    for k in range(6):
        rep.advance(500)
        if k == 2:
            rep._grow()
        nl = rep.cnt[L.C_NLIVE]
        live = rep.freel[:nl, L.F_LIVE]
        assert sorted(live) == sorted(np.flatnonzero(rep.ipt[:, L.KIND] != L.FREE))
        assert np.array_equal(rep.freel[live, L.F_LPOS], np.arange(nl))
        free = np.flatnonzero(rep.ipt[:, L.KIND] == L.FREE)
        assert np.all(rep.freel[free, L.F_LPOS] == -1)
        assert rep.cnt[L.C_NFREE] + nl == rep.fpt.shape[0]


def test_dilute_bath_geometry_and_equilibrium():
    """Below n L^2 = DILUTE the confinement disk grows like n^(-1/2) (R_in - W_c fixed, R
    inside the window, every point of R active); at alpha = 1 the bath around the needle
    is then still at equilibrium (k = 4 error bars + 1 %) and the needle at equipartition."""
    w, r = md._implicit_geometry(0.01, 20.0)
    assert w == pytest.approx(md.CONFINE_IMPLICIT * math.sqrt(10.0))
    assert r - w == pytest.approx(md.R_INNER - md.CONFINE_IMPLICIT)
    assert md._implicit_geometry(0.5, 20.0) == (md.CONFINE_IMPLICIT, md.R_INNER)
    w5, r5 = md._implicit_geometry(1e-4, 5.0)
    assert r5 <= 2.5 + 1e-12
    rep = Replica(Scene(1.0, density=0.02), 20.0, "thermal", np.random.SeedSequence(2), 0.0,
                  far_bath="implicit")
    assert rep.fp[L.P_RACT] > rep.fp[L.P_RIN] + rep.fp[L.P_WCONF]
    r = explicit_md.run(Scene(1.0, density=0.02), 60_000, replicas=8, seed=6)
    b = r.bath
    # rings of width L/2 (k = 4 error bars, no allowance)
    d, de, T, Te = _rings(b, [0.25, 0.75, 1.25, 1.75, 2.25])
    assert np.all(np.abs(d - 1) <= 4 * de)  # k = 4
    assert np.all(np.abs(T - 1) <= 4 * Te)  # k = 4
    assert abs(r.gamma_T.value - 1) <= 4 * r.gamma_T.error  # k = 4
    assert abs(r.gamma_R.value - 1) <= 4 * r.gamma_R.error  # k = 4
    assert r.diagnostics["anomalies"] == 0
