"""Event-driven MD of one hard needle among non-interacting bath points (public API).

The needle (mass M = 1, length L = 1, inertia I) moves among point particles of mass m
at density n inside a square window of side ``box`` (units of L) whose walls are
thermal (flux-weighted re-emission at the bath temperature T, docs/physics.md "Explicit event-driven MD") or specular
(for conservation tests). Points do not interact with each other; needle-point
collisions follow docs/physics.md "Collision rule" with restitution alpha. The window is
re-centred on the needle whenever the needle centre has moved a quarter of a box
side from the window's centre, so the needle never comes near a wall however far it
drifts.

Far bath (``far_bath``). Bath points do not interact with each other, and a thermally
re-emitted point is a fresh equilibrium point, so with ``"implicit"`` (the needle-disk
bath) only the points inside the needle's disk of radius L/2 are simulated, together with
those that have touched the needle, until the window's wall; fresh points enter the disk
with the equilibrium flux, except those whose straight line would have touched the needle
since it entered the window (``explicit_md._bath_implicit``). The cost per collision then
does not depend on the box; it is the default (:data:`DEFAULT_FAR_BATH`) with thermal walls.
``"explicit"`` simulates every point of the window (and is the mode of specular walls).

gamma_T = M <v^2>_t / (2T) and gamma_R = I <omega^2>_t / T are exact time averages over
free flights (docs/physics.md "DSMC of the homogeneous Boltzmann equation": averages at collisions are biased), pooled over the replicas
(each replica's ratio weighted by its denominator: its simulated time, or its collisions).
Error bars follow the one rule of :func:`needlebath.stats.choose_error_bar`: the standard
error over independent replicas with at least :data:`needlebath.stats.FEW_REPLICAS`
replicas; with fewer, the larger of it and the pooled Flyvbjerg-Petersen blocking error of
each replica's own time series (one replica: the blocking error alone). The series is
:data:`SNAPSHOTS` consecutive stretches of equal numbers of collisions per replica; the
time average is a ratio, so blocking is applied to its linearisation
(:func:`needlebath.stats.ratio_blocking_error`).

Inelastic collapse (docs/physics.md "Inelastic collapse") is regularised with a named parameter
``collapse_speed`` v_c (for alpha < 1): a collision leaves the pair separating with
normal speed max(alpha |g|, v_c) instead of alpha |g|. The geometric bouncing sequence
on the leading face of a turning needle then ends, after ~log(v_c/|g|)/log(alpha)
bounces, in elastic *hops* of normal speed v_c, whose trajectory converges to
frictionless sliding contact (a bead on a rotating rod, energy and angular momentum
conserved) as v_c -> 0; a hop lasts at least ~2 v_c/D2, so no run can stall. Hops are
counted apart from collisions (``hops_per_collision``). Another point hitting the
needle during a sustained contact is an ordinary collision of the needle alone; the
sliding point is then met again at once by the needle's new motion (a hop), which
is the hard-body limit of a simultaneous contact. The bias of the regularisation
(energy given to contacts slower than v_c, and the hop approximation of sliding)
vanishes as v_c -> 0 (``tests/test_md_slow.py``; README states the measured bias).
"""

from __future__ import annotations

import math
import time

import numpy as np

from needlebath._rng import maxwellian_start, replica_streams
from needlebath.limits import MAX_COLLISIONS, check_count, check_progress, check_seed, check_start, check_times
from needlebath.parallel import Tracker, replica_map
from needlebath.result import Cost, EnsembleRelaxation, Estimate, Provenance
from needlebath.scene import M, InputError, Scene, check_number
from needlebath.arrival_measures import arrival_measures, ratio_estimate
from needlebath.stats import histogram

from . import _layout
from .plan import (BATH_BINS, BOX_BINS, HIST_BINS, HIST_RANGE, MIN_BOX, SNAPSHOTS,
                   _check_far_bath, _check_returns, _profile_range, check_inputs, default_burn_in)
from .replica import RelaxRun, Replica, ReplicaRun
from .results import ARRIVAL_MEASURES, BathProfile, MDResult

__all__ = ["run", "relax"]

#: Dynamics and bath-profile Monte Carlo: the generator streams of one replica.
STREAMS = 2


def _spread(x):
    """Mean over replicas (axis 0) of a per-replica profile and its standard error, bin by
    bin over the replicas where the bin is defined (NaN where none is, or one for the error)."""
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x)
    k = ok.sum(0)
    total = np.where(ok, x, 0.0).sum(0)
    mean = np.divide(total, k, out=np.full(x.shape[1], np.nan), where=k > 0)
    dev2 = np.where(ok, (x - mean) ** 2, 0.0).sum(0)
    err = np.sqrt(np.divide(dev2, k * (k - 1.0), out=np.full(x.shape[1], np.nan), where=k > 1))
    return mean, err


def run(scene: Scene, collisions: int, *, replicas: int = 4, seed: int = 0, workers: int | None = 1,
        box: float | None = None, walls: str = "thermal", histograms: bool = False,
        progress=None, collapse_speed: float | None = None, burn_in_time: float | None = None,
        burn_in_collisions: int | None = None, bath: bool = True, far_bath: str | None = None,
        returns: bool = True) -> MDResult:
    """Event-driven MD of the needle in an explicit bath; temperatures with error bars.

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio m/M, inertia I/(M L^2), density n L^2, temperature T.
    collisions : int
        Needle-point collisions (contacts that are not hops) to average over, total over
        replicas, after burn-in.
    replicas : int
        Independent replicas (>= 1); replica i draws from
        ``SeedSequence(seed).spawn(replicas)[i]`` (:func:`needlebath._rng.replica_streams`).
        Error bars: the replica standard error with >= :data:`needlebath.stats.FEW_REPLICAS`
        replicas; with fewer, the larger of it and the pooled blocking error (one replica:
        blocking alone; ``error_bars`` says which, ``warnings`` when the two disagree or
        blocking found no plateau).
    seed : int
        Root seed.
    workers : int or None
        Threads running replicas concurrently (the kernels release the GIL; None: every
        core this process may use); the result does not depend on it.
    box : float, optional
        Side of the square bath window in units of L (default :data:`DEFAULT_BOX`,
        at least :data:`MIN_BOX`). The window follows the needle.
    walls : {"thermal", "specular"}
        Thermal walls re-emit points with the flux-weighted Maxwellian at T; specular
        walls reflect them (for conservation tests; the bath then keeps its initial
        temperature only on average).
    histograms : bool
        Sample the needle's normal/axial velocity and omega on a uniform time grid.
    progress : callable, optional
        Called with the fraction done (0..1) from the calling thread.
    collapse_speed : float or None
        Regularisation speed v_c of inelastic collapse, units of sqrt(T/M) (module doc);
        None: :func:`needlebath._contact.default_collapse_speed` (alpha, m/M), recorded in
        ``parameters.collapse_speed``.
    burn_in_time : float, optional
        Simulated time discarded per replica, units of L sqrt(M/T).
    burn_in_collisions : int, optional
        Or: collisions discarded per replica. At most one of the two; neither (default):
        :func:`needlebath.explicit_md.plan.default_burn_in` collisions.
    bath : bool
        Sample the bath density/temperature profiles (O(N) per sample, spaced in time).
    far_bath : {"implicit", "explicit"}, optional
        Default: :data:`DEFAULT_FAR_BATH` where it applies (thermal walls), otherwise
        ``explicit``; the mode that ran is recorded in the result. ``explicit``: every
        point of the window is simulated (cost per collision grows like the box side).
        ``implicit``: the same model, simulating only the points inside the needle's disk
        of radius L/2 and the points that have touched the needle, until they reach the
        wall; fresh equilibrium points enter the disk with the equilibrium flux unless
        their line has touched the needle since it entered the window (module
        ``explicit_md._bath_implicit``). Thermal walls only. The bath profiles, out to
        min(B/4, :data:`PROFILE_RANGE`) from the needle, count the tracked points and add
        the untracked bath by Monte Carlo (``_bath_implicit.sample_bath``); the slab
        profile across the window is not sampled (NaN).
    returns : bool
        True (default): the MD. False: the overlap-only MD (implicit far bath only): every
        point is forgotten as soon as it leaves the needle's disk, touched or not, and
        fresh entries are not checked against the needle's past, so every arrival is a
        fresh equilibrium one (as in the encounter limit) while several points can be
        inside the disk at once; its ``returning_fraction`` is 0.

    Returns
    -------
    MDResult
    """
    replicas, workers, box, vc = check_inputs(scene, replicas, workers, box, walls, collapse_speed)
    collisions = check_count("collisions", collisions, replicas, MAX_COLLISIONS)
    seed = check_seed(seed)
    check_progress(progress)
    far_bath = _check_far_bath(far_bath, walls, box)
    returns = _check_returns(returns, far_bath)
    if burn_in_time is not None and burn_in_collisions is not None:
        raise InputError("give burn_in_time or burn_in_collisions, not both")
    burn_time = None if burn_in_time is None else check_number(
        "burn_in_time", burn_in_time, low=0.0, low_open=False, unit="L sqrt(M/T)") * math.sqrt(M / scene.temperature)
    if burn_in_time is None:
        burn_coll = default_burn_in(scene, box) if burn_in_collisions is None else \
            check_count("burn_in_collisions", burn_in_collisions, 0, MAX_COLLISIONS)
        burn_expected = burn_coll
    else:
        burn_coll = None
        rate = float(scene.density * math.sqrt(2.0 * scene.temperature / math.pi)
                     * math.sqrt(1.0 / scene.mass_ratio + 1.0))  # the Boltzmann rate, for progress only
        burn_expected = int(burn_time * rate) + 1
    per = [collisions // replicas + (1 if i < collisions % replicas else 0) for i in range(replicas)]
    streams = replica_streams(seed, replicas, STREAMS)

    t_compile = time.perf_counter()
    _warm_up(far_bath)
    compile_seconds = time.perf_counter() - t_compile
    tracker = Tracker(replicas, sum(per) + burn_expected * replicas, progress, workers == 1 or replicas == 1)

    def one(i):
        c0 = time.thread_time()
        rep = Replica(scene, box, walls, streams[i], vc, histograms=histograms, bath=bath, far_bath=far_bath,
                      returns=returns)
        chunk = max(1000, min(200_000, (per[i] + burn_expected) // 50 + 1))
        # burn-in, in chunks (progress counts at most the expected burn-in)
        if burn_time is None:
            for k in range(0, burn_coll, chunk):
                rep.advance(min(chunk, burn_coll - k))
                tracker.update(i, min(k + chunk, burn_coll))
        else:
            while rep.time < burn_time:
                rep.advance(chunk, t_stop=burn_time)
                tracker.update(i, min(rep.acc[_layout.A_COLL], burn_expected))
        burned_collisions, burned_time = float(rep.acc[_layout.A_COLL]), rep.time
        rep.reset_statistics()
        # production in SNAPSHOTS stretches of (nearly) equal collision counts; the
        # accumulators after each stretch give the series for the blocking error
        nsnap = min(SNAPSHOTS, per[i])
        bounds = [per[i] * k // nsnap for k in range(nsnap + 1)]
        snaps = np.empty((nsnap, len(_SERIES_COLS)))
        for k in range(nsnap):
            left = bounds[k + 1] - bounds[k]
            while left > 0:
                step = min(chunk, left)
                rep.advance(step)
                left -= step
                tracker.update(i, burn_expected + bounds[k + 1] - left)
            snaps[k] = rep.acc[_SERIES_COLS]
        return ReplicaRun(rep, snaps, burned_collisions, burned_time, time.thread_time() - c0)

    t0 = time.perf_counter()
    outs = list(replica_map(one, range(replicas), workers, tracker))
    wall = time.perf_counter() - t0
    if progress is not None:
        progress(1.0)
    given = {"burn_in_time": burn_in_time} if burn_in_time is not None else {"burn_in_collisions": burn_coll}
    return _collect(scene, outs, seed=seed, box=box, walls=walls, far_bath=far_bath, returns=returns, vc=vc,
                    histograms=histograms,
                    bath=bath, replicas=replicas, collisions=collisions, cost_wall=wall,
                    compile_seconds=compile_seconds, burn_in=given)


_WARM = set()


def _warm_up(far_bath):
    """Compile (or load from cache) the kernels of one far-bath mode once, on a tiny
    system, so that the cost of compilation is reported apart from the simulation."""
    if far_bath in _WARM:
        return
    seq = np.random.SeedSequence(0)
    if far_bath == "implicit":
        rep = Replica(Scene(0.5, density=0.2), MIN_BOX, "thermal", seq, 0.01,
                      histograms=True, bath=True, far_bath="implicit")
        rep.advance(5)
        rep._grow()
    else:
        rep = Replica(Scene(0.5, density=0.2), MIN_BOX, "thermal", seq, 0.01, histograms=True, bath=True,
                      far_bath="explicit")
    rep.advance(5)
    rep.set_needle(0.1, 0.2, 0.3)
    _WARM.add(far_bath)


#: Accumulator columns kept after each production stretch (for the blocking errors).
_SERIES_COLS = [_layout.A_TIME, _layout.A_V2, _layout.A_W2, _layout.A_VN2, _layout.A_VA2, _layout.A_COLL, _layout.A_RECOLL, _layout.A_CONTACT, _layout.A_REG,
                _layout.A_FLUX, _layout.A_EFLUX, _layout.A_ENTER, _layout.A_ENTER_RET, _layout.A_EKIN_FRESH, _layout.A_EKIN_RET, _layout.A_PASSAGES,
                _layout.A_OVERLAPPED]


def _estimate(name, A, snaps, num, den, scale, warnings, error_bars):
    """One ratio quantity, scale * sum(acc[num]) / sum(acc[den]), pooled over replicas (each
    replica's ratio weighted by its denominator) with the error bar of the one rule
    (:func:`needlebath.arrival_measures.ratio_estimate`)."""
    series = [np.diff(s, axis=0, prepend=0.0) for s in snaps]
    a, d = A[:, num], A[:, den]
    sa = [inc[:, _SERIES_COLS.index(num)] for inc in series]
    sd = [inc[:, _SERIES_COLS.index(den)] for inc in series]
    return ratio_estimate(name, a, d, sa, sd, scale, warnings, error_bars)


#: The accumulator columns of the arrival tallies (needlebath.arrival_measures.TALLIES).
_ARRIVAL_COLS = {"entries": _layout.A_ENTER, "returning_entries": _layout.A_ENTER_RET, "fresh_energy": _layout.A_EKIN_FRESH,
                 "returning_energy": _layout.A_EKIN_RET, "equilibrium_flux": _layout.A_FLUX,
                 "equilibrium_energy_flux": _layout.A_EFLUX}


def _arrivals(A, snaps, density, warnings, error_bars):
    """The arrival measures and the correlations of the fed rung's inputs
    (:func:`needlebath.arrival_measures.arrival_measures`) from the accumulators."""
    series = [np.diff(s, axis=0, prepend=0.0) for s in snaps]
    tallies = {k: A[:, c] for k, c in _ARRIVAL_COLS.items()}
    stretches = [{k: inc[:, _SERIES_COLS.index(c)] for k, c in _ARRIVAL_COLS.items()} for inc in series]
    return arrival_measures(tallies, stretches, density, warnings, error_bars)


def _collect(scene, outs, *, seed, box, walls, far_bath, returns, vc, histograms, bath, replicas, collisions,
             cost_wall, compile_seconds, burn_in) -> MDResult:
    reps = [o.replica for o in outs]
    snaps = [o.stretches for o in outs]
    T = scene.temperature
    I = scene.inertia
    A = np.array([r.acc for r in reps])
    ttot = A[:, _layout.A_TIME]
    coll = A[:, _layout.A_COLL]
    ncoll = int(coll.sum())
    events = float(A[:, _layout.A_EVENTS].sum())
    est, error_bars, warnings = {}, {}, []
    for name, num, den, scale in (
            ("gamma_T", _layout.A_V2, _layout.A_TIME, 0.5 * M / T), ("gamma_R", _layout.A_W2, _layout.A_TIME, I / T),
            ("gamma_normal", _layout.A_VN2, _layout.A_TIME, M / T), ("gamma_axial", _layout.A_VA2, _layout.A_TIME, M / T),
            ("recollision_fraction", _layout.A_RECOLL, _layout.A_COLL, 1.0),
            ("contact_time_fraction", _layout.A_CONTACT, _layout.A_TIME, 1.0),
            ("hops_per_collision", _layout.A_REG, _layout.A_COLL, 1.0)):
        est[name] = _estimate(name, A, snaps, num, den, scale, warnings, error_bars)
    # the arrival measures: what enters the needle's disk against the equilibrium flux at
    # the needle's own velocity
    measured, arrival_corr = _arrivals(A, snaps, scene.density, warnings, error_bars)
    est.update(measured)
    est["overlap_fraction"] = _estimate("overlap_fraction", A, snaps, _layout.A_OVERLAPPED, _layout.A_PASSAGES, 1.0,
                                        warnings, error_bars)
    # collisions per unit time L sqrt(M/T), as the DSMC's
    est["collision_frequency"] = _estimate("collision_frequency", A, snaps, _layout.A_COLL, _layout.A_TIME,
                                           math.sqrt(M / T), warnings, error_bars)
    diagnostics = {
        "events_per_collision": events / max(ncoll, 1),
        "wall_events_per_collision": float(A[:, _layout.A_WALLS].sum()) / max(ncoll, 1),
        "wakeups_per_collision": float(A[:, _layout.A_WAKES].sum()) / max(ncoll, 1),
        "disk_entries_per_collision": float(A[:, _layout.A_ENTER].sum()) / max(ncoll, 1),
        "cap_replans": int(A[:, _layout.A_REPLAN].sum()),
        "recentrings": int(A[:, _layout.A_RECENTRE].sum()),
        "suspended_searches": int(A[:, _layout.A_RESCAN].sum()),
        "not_approaching_contacts": int(A[:, _layout.A_NOTAPP].sum()),
        "anomalies": int(A[:, _layout.A_ANOM].sum()),
        "simulated_time": float(ttot.sum()),
        "points_per_replica": reps[0].n_points,
        "far_bath": far_bath,
        # the denominators of the arrival measures: the equilibrium entry rate n L E|u - V| and
        # the mean kinetic energy of the equilibrium flux's entering points, time-averaged
        # over the needle's velocity V
        "equilibrium_entry_rate": float(scene.density * A[:, _layout.A_FLUX].sum() / ttot.sum()),
        "equilibrium_entry_energy": float(A[:, _layout.A_EFLUX].sum() / A[:, _layout.A_FLUX].sum()),
    }
    hists = None
    if histograms:
        edges_v = np.linspace(-HIST_RANGE, HIST_RANGE, HIST_BINS + 1) * math.sqrt(T / M)
        edges_w = np.linspace(-HIST_RANGE, HIST_RANGE, HIST_BINS + 1) * math.sqrt(T / I)
        samples = A[:, _layout.A_HISTN]
        hists = {name: histogram(edges_v if k < 2 else edges_w, [r.samples.hist[k] for r in reps], samples,
                                 [r.samples.hmom[k] for r in reps])
                 for k, name in enumerate(("v_normal", "v_axial", "omega"))}
    if far_bath == "implicit":
        tt = float(ttot.sum())
        diagnostics.update({
            "tracked_points_at_end": [r.tracked for r in reps],
            "fresh_entries_per_unit_time": float(A[:, _layout.A_FRESH].sum()) / tt,
            "fresh_entries_rejected_fraction": float(A[:, _layout.A_FRESHREJ].sum())
            / max(float(A[:, _layout.A_FRESH].sum()), 1),
            "flights_examined_per_fresh_entry": float(A[:, _layout.A_TRACE].sum())
            / max(float(A[:, _layout.A_FRESH].sum()), 1),
            "lookback_overflows": int(A[:, _layout.A_LOOKBACK].sum()),
            "lookback_overflow_fraction": float(A[:, _layout.A_LOOKBACK].sum())
            / max(float(A[:, _layout.A_FRESH].sum()), 1),
            # the ring of flights covers the backward checks' horizon (it grows to do so)
            "flight_ring_sizes": [int(r.disk.flights.shape[0]) for r in reps],
            "lookback_horizon": max(float(r.fs[_layout.S_HORIZON]) for r in reps) / math.sqrt(M / T),
        })
    profile = _bath_profile(scene, reps, A, box, far_bath) if bath else None
    reem = None
    if walls == "thermal":
        reem = np.concatenate([r.samples.reemitted[: int(r.acc[_layout.A_REEMN])] for r in reps])
    cost = Cost(collisions=ncoll, encounters=int(A[:, _layout.A_ENCOUNTERS].sum()), hops=int(A[:, _layout.A_REG].sum()),
                events=int(events), wall_seconds=cost_wall,
                compile_seconds=compile_seconds, cpu_seconds=float(sum(o.cpu_seconds for o in outs)))
    prov = Provenance.of("md", seed, box=box, walls=walls, far_bath=far_bath, returns=returns, replicas=replicas,
                         collisions=collisions, collapse_speed=vc, **burn_in)
    burned_time = np.array([o.burn_in_time for o in outs])
    burned_collisions = np.array([o.burn_in_collisions for o in outs])
    return MDResult(scene=scene, gamma_T=est["gamma_T"], gamma_R=est["gamma_R"], cost=cost, provenance=prov,
                    box=box, walls=walls, far_bath=far_bath, returns=returns, collapse_speed=vc,
                    burn_in_time=float(burned_time.mean() / math.sqrt(M / T)),
                    burn_in_collisions=float(burned_collisions.mean()),
                    recollision_fraction=est["recollision_fraction"],
                    contact_time_fraction=est["contact_time_fraction"],
                    hops_per_collision=est["hops_per_collision"], gamma_normal=est["gamma_normal"],
                    gamma_axial=est["gamma_axial"], collision_frequency=est["collision_frequency"],
                    **{q: est[q] for q in ARRIVAL_MEASURES},
                    bath=profile, histograms=hists, reemitted=reem, diagnostics=diagnostics,
                    replica_gamma_T=0.5 * M * A[:, _layout.A_V2] / ttot / T, replica_gamma_R=I * A[:, _layout.A_W2] / ttot / T,
                    error_bars=error_bars, warnings=tuple(warnings), arrival_correlation=arrival_corr)


def _bath_profile(scene, reps, A, box, far_bath) -> BathProfile:
    """Density and temperature of the bath against the distance from the needle, and across
    the window in slabs (explicit far bath only), each the mean over replicas with its
    standard error."""
    n, T = scene.density, scene.temperature
    rmax = _profile_range(box, far_bath == "implicit")
    redges = np.linspace(0, rmax, BATH_BINS + 1)
    samples = np.maximum(A[:, _layout.A_BATHN], 1.0)
    if far_bath == "implicit":
        # tracked points plus the Monte Carlo integral of the untracked bath, over the
        # time-integrated area of each annulus (see _bath_implicit.sample_bath)
        dens = np.array([r.samples.radial[:, 0] / np.maximum(r.samples.area, 1e-300) / n for r in reps])
    else:
        area = np.pi * np.diff(redges ** 2)
        dens = np.array([r.samples.radial[:, 0] / s / area / n for r, s in zip(reps, samples)])
    with np.errstate(invalid="ignore", divide="ignore"):
        temp = np.array([r.samples.radial[:, 1] / r.samples.radial[:, 0] / T for r in reps])
        xedges = np.linspace(-0.5 * box, 0.5 * box, BOX_BINS + 1)
        slab = box * np.diff(xedges)
        bd = np.array([r.samples.slabs[:, 0] / s / slab / n for r, s in zip(reps, samples)])
        bt = np.array([r.samples.slabs[:, 1] / r.samples.slabs[:, 0] / T for r in reps])
    if far_bath == "implicit":  # no slab profile: the window is not simulated
        bd = np.full_like(bd, np.nan)
        bt = np.full_like(bt, np.nan)
    return BathProfile(0.5 * (redges[1:] + redges[:-1]), *_spread(dens), *_spread(temp),
                       0.5 * (xedges[1:] + xedges[:-1]), *_spread(bd), *_spread(bt))


def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times, *, replicas: int = 64, seed: int = 0,
          workers: int | None = 1, box: float | None = None, walls: str = "thermal",
          collapse_speed: float | None = None, progress=None,
          far_bath: str | None = None, returns: bool = True) -> EnsembleRelaxation:
    """Ensemble relaxation gamma_T(t), gamma_R(t) of a needle started from Maxwellians at
    (gamma_T0, gamma_R0) in an equilibrium bath (no burn-in).

    Parameters
    ----------
    scene : Scene
    gamma_T0, gamma_R0 : float
        Initial temperature ratios of the needle (gamma_T0 > 0, gamma_R0 >= 0).
    times : array_like
        Non-decreasing times >= 0, units of L sqrt(M/T).
    replicas : int
        Ensemble size (>= 2); replica i draws from ``SeedSequence(seed).spawn(replicas)[i]``,
        its needle's start too (:func:`needlebath._rng.maxwellian_start`).
    seed, workers, box, walls, collapse_speed, progress, far_bath, returns
        As in :func:`run` (``progress``: the fraction of replicas done).

    Returns
    -------
    needlebath.result.EnsembleRelaxation
        Ensemble means of M v^2/(2T) and I omega^2/T at ``times`` with standard errors,
        the scene, the ensemble size, the cost (needle collisions and events over the
        ensemble) and the provenance (seed, version, parameters).
    """
    replicas, workers, box, vc = check_inputs(scene, replicas, workers, box, walls, collapse_speed, min_replicas=2)
    seed = check_seed(seed)
    check_progress(progress)
    far_bath = _check_far_bath(far_bath, walls, box)
    returns = _check_returns(returns, far_bath)
    g0 = check_start(gamma_T0, gamma_R0)
    t = check_times(times)
    t_compile = time.perf_counter()
    _warm_up(far_bath)
    compile_seconds = time.perf_counter() - t_compile
    t0, c0 = time.perf_counter(), time.process_time()
    T = scene.temperature
    tu = math.sqrt(M / T)  # L sqrt(M/T)
    streams = replica_streams(seed, replicas, STREAMS)
    tracker = Tracker(replicas, replicas, progress, workers == 1 or replicas == 1)

    def one(i):
        rep = Replica(scene, box, walls, streams[i], vc, bath=False, far_bath=far_bath, returns=returns)
        vx, vy, om, _ = maxwellian_start(rep.streams.dynamics, T, M, scene.inertia, *g0)
        rep.set_needle(vx, vy, om)
        e = np.empty((2, t.size))
        for k, tk in enumerate(t):
            tracker.check()
            rep.advance(10**12, t_stop=tk * tu)
            fs = rep.fs
            e[0, k] = 0.5 * M * (fs[_layout.S_VX] ** 2 + fs[_layout.S_VY] ** 2) / T
            e[1, k] = scene.inertia * fs[_layout.S_OM] ** 2 / T
        tracker.update(i, 1)
        return RelaxRun(e, rep.acc[_layout.A_COLL], rep.acc[_layout.A_REG], rep.acc[_layout.A_EVENTS])

    outs = list(replica_map(one, range(replicas), workers, tracker))
    e = np.array([o.energies for o in outs])  # (replicas, 2, times)
    sq = math.sqrt(replicas)
    cost = Cost(collisions=int(sum(o.collisions for o in outs)), hops=int(sum(o.hops for o in outs)),
                events=int(sum(o.events for o in outs)), wall_seconds=time.perf_counter() - t0,
                compile_seconds=compile_seconds, cpu_seconds=time.process_time() - c0)
    prov = Provenance.of("md", seed, task="relax", replicas=replicas, gamma_T0=g0[0], gamma_R0=g0[1],
                         box=box, walls=walls, collapse_speed=vc, far_bath=far_bath, returns=returns)
    return EnsembleRelaxation(t, e[:, 0].mean(0), e[:, 1].mean(0), e[:, 0].std(0, ddof=1) / sq,
                              e[:, 1].std(0, ddof=1) / sq, scene=scene, replicas=replicas, cost=cost, provenance=prov)
