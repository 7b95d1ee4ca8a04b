"""Event-driven MD of one hard needle among non-interacting bath points (public API).

The needle (mass M = 1, length L = 1, inertia I) moves among point particles of mass m
at density n inside a square window of side ``box`` (units of L) whose walls are
thermal (flux-weighted re-emission at the bath temperature T, PHYSICS.md) or specular
(for conservation tests). Points do not interact with each other; needle-point
collisions follow the rule of PHYSICS.md with restitution alpha. The window is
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
free flights (PHYSICS.md: averages at collisions are biased). Error bars follow the
DSMC's rule (``dsmc.solver``): the standard error over independent replicas with at
least :data:`needlebath.stats.FEW_REPLICAS` replicas; with fewer, the larger of it and the pooled
Flyvbjerg-Petersen blocking error of each replica's own time series (one replica: the
blocking error alone). The series is :data:`SNAPSHOTS` consecutive stretches of equal
numbers of collisions per replica; the time average is a ratio (integral of v^2 over
the simulated time), so blocking is applied to its linearisation
z_k = (a_k - gamma t_k) / <t_k> (a_k, t_k: the stretch's integral and duration), whose
mean has the ratio's variance to first order (``_blocking_error``).

Inelastic collapse (PHYSICS.md) is regularised with a named parameter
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
vanishes as v_c -> 0; it is measured in ``tests/test_md_slow.py`` (no effect within
0.3 % for v_c from 0.04 to 0.0025 at alpha = 0.5, M = m, n L^2 = 1).
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from needlebath.result import Cost, EnsembleRelaxation, Estimate, Histogram, Provenance
from needlebath.limits import check_times
from needlebath.scene import InputError, Scene, check_number

from needlebath.stats import blocking, blocking_plateau, choose_error_bar

from . import _layout as K
from .plan import (BATH_BINS, BOX_BINS, DEFAULT_COLLAPSE_SPEED, HIST_BINS, HIST_RANGE, MIN_BOX, SNAPSHOTS, _check_far_bath, _check_inputs, _profile_range, default_burn_in)
from .replica import Replica
from .results import BathProfile, MDResult

__all__ = ["run", "relax"]


def _nan_stats(x, sq):
    if np.all(np.isnan(x)):
        return np.full(x.shape[1], np.nan), np.full(x.shape[1], np.nan)
    return np.nanmean(x, 0), np.nanstd(x, 0, ddof=1) / sq


def _stats(values: np.ndarray) -> Estimate:
    v = np.asarray(values, dtype=float)
    return Estimate(float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan)


def run(scene: Scene, collisions: int, *, replicas: int = 4, seed: int = 0, workers: int = 1,
        box: float | None = None, walls: str = "thermal", histograms: bool = False,
        progress=None, collapse_speed: float = DEFAULT_COLLAPSE_SPEED, burn_in: int | None = None,
        bath: bool = True, far_bath: str | None = None) -> MDResult:
    """Event-driven MD of the needle in an explicit bath; temperatures with error bars.

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio m/M, inertia I/(M L^2), density n L^2, temperature T.
    collisions : int
        Needle-point collisions to average over, total over replicas, after burn-in
        (every collision counts, including the hops of a sustained contact).
    replicas : int
        Independent replicas (>= 1). Replica i uses
        ``numpy.random.SeedSequence(seed).spawn(replicas)[i]``. Error bars: the replica
        standard error with >= :data:`needlebath.stats.FEW_REPLICAS` replicas; with fewer, the larger of
        it and the pooled blocking error (one replica: blocking alone; ``error_bars``
        says which, ``warnings`` when the two disagree or blocking found no plateau).
    seed : int
        Root seed.
    workers : int
        Threads running replicas concurrently (the kernels release the GIL); the result
        does not depend on it.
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
        Called with the fraction done (0..1).
    collapse_speed : float
        Regularisation speed v_c of inelastic collapse, units of sqrt(T/M) (module doc).
    burn_in : int, optional
        Collisions discarded per replica (default :func:`default_burn_in`).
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

    Returns
    -------
    MDResult
    """
    collisions, replicas, workers, box, vc = _check_inputs(scene, collisions, replicas, workers,
                                                           box, walls, collapse_speed)
    far_bath = _check_far_bath(far_bath, walls, box)
    if collisions < replicas:
        raise InputError(f"collisions ({collisions}) must be at least the number of replicas ({replicas})")
    if burn_in is None:
        burn_in = default_burn_in(scene, box)
    elif isinstance(burn_in, bool) or not isinstance(burn_in, (int, np.integer)) or burn_in < 0:
        raise InputError(f"burn_in must be a non-negative whole number, got {burn_in!r}")
    per = [collisions // replicas + (1 if i < collisions % replicas else 0) for i in range(replicas)]
    seeds = np.random.SeedSequence(seed).spawn(replicas)

    t_compile = time.perf_counter()
    _warm_up()
    compile_seconds = time.perf_counter() - t_compile

    lock = threading.Lock()
    done = [0] * replicas
    total = sum(per) + burn_in * replicas

    def report(i, k):
        if progress is None:
            return
        with lock:
            done[i] = k
            progress(sum(done) / total)

    def one(i):
        t0 = time.perf_counter()
        c0 = time.thread_time()
        rep = Replica(scene, box, walls, seeds[i], vc, histograms=histograms, bath=bath,
                      far_bath=far_bath)
        chunk = max(1000, min(200_000, (per[i] + burn_in) // 50 + 1))
        sofar = 0

        def advance(n):  # in chunks, reporting progress
            nonlocal sofar
            while n > 0:
                step = min(chunk, n)
                rep.advance(step)
                n -= step
                sofar += step
                report(i, sofar)

        advance(burn_in)
        rep.reset_statistics()
        # production in SNAPSHOTS stretches of (nearly) equal collision counts; the
        # accumulators after each stretch give the series for the blocking error
        nsnap = min(SNAPSHOTS, per[i])
        bounds = [per[i] * k // nsnap for k in range(nsnap + 1)]
        snaps = np.empty((nsnap, len(_SERIES_COLS)))
        for k in range(nsnap):
            advance(bounds[k + 1] - bounds[k])
            snaps[k] = rep.acc[_SERIES_COLS]
        rep.snapshots = snaps
        return rep, time.perf_counter() - t0, time.thread_time() - c0

    t0 = time.perf_counter()
    if workers == 1 or replicas == 1:
        outs = [one(i) for i in range(replicas)]
    else:
        with ThreadPoolExecutor(max_workers=min(workers, replicas)) as pool:
            outs = list(pool.map(one, range(replicas)))
    wall = time.perf_counter() - t0
    reps = [o[0] for o in outs]
    with warnings.catch_warnings():
        if replicas == 1:  # the spreads of the profiles and histograms over one replica are NaN
            warnings.simplefilter("ignore", RuntimeWarning)
        return _collect(scene, reps, seed=seed, box=box, walls=walls, far_bath=far_bath, vc=vc,
                        burn_in=burn_in, histograms=histograms, bath=bath, replicas=replicas,
                        collisions=collisions, cost_wall=wall, cost_cpu=sum(o[2] for o in outs),
                        compile_seconds=compile_seconds)


_WARM = False


def _warm_up():
    """Compile (or load from cache) the kernels once, on a tiny system, so that the cost
    of compilation is reported apart from the simulation."""
    global _WARM
    if _WARM:
        return
    rep = Replica(Scene(0.5, density=0.2), MIN_BOX, "thermal", np.random.SeedSequence(0), 0.01,
                  histograms=True, bath=True)
    rep.advance(5)
    rep = Replica(Scene(0.5, density=0.2), MIN_BOX, "thermal", np.random.SeedSequence(0), 0.01,
                  histograms=True, bath=True, far_bath="implicit")
    rep.advance(5)
    rep._grow()
    rep.advance(5)
    _WARM = True


def _collect(scene, reps, *, seed, box, walls, far_bath, vc, burn_in, histograms, bath, replicas, collisions,
             cost_wall, cost_cpu, compile_seconds) -> MDResult:
    T = scene.temperature
    I = scene.inertia
    A = np.array([r.acc for r in reps])
    ttot = A[:, K.A_TIME]
    gT = 0.5 * A[:, K.A_V2] / ttot / T
    gR = I * A[:, K.A_W2] / ttot / T
    gN = A[:, K.A_VN2] / ttot / T
    gA = A[:, K.A_VA2] / ttot / T
    coll = A[:, K.A_COLL]
    recoll = A[:, K.A_RECOLL] / coll
    contact = A[:, K.A_CONTACT] / ttot
    reg = A[:, K.A_REG] / coll
    ncoll = int(coll.sum())
    events = float(A[:, K.A_EVENTS].sum())
    diagnostics = {
        "events_per_collision": events / max(ncoll, 1),
        "wall_events_per_collision": float(A[:, K.A_WALLS].sum()) / max(ncoll, 1),
        "wakeups_per_collision": float(A[:, K.A_WAKES].sum()) / max(ncoll, 1),
        "disk_entries_per_collision": float(A[:, K.A_ENTER].sum()) / max(ncoll, 1),
        "cap_replans": int(A[:, K.A_REPLAN].sum()),
        "recentrings": int(A[:, K.A_RECENTRE].sum()),
        "suspended_searches": int(A[:, K.A_RESCAN].sum()),
        "not_approaching_contacts": int(A[:, K.A_NOTAPP].sum()),
        "anomalies": int(A[:, K.A_ANOM].sum()),
        "simulated_time": float(ttot.sum()),
        "points_per_replica": reps[0].n_points,
        "far_bath": far_bath,
        "collisions_per_unit_time": float(coll.sum() / ttot.sum()),
    }
    hists = None
    if histograms:
        hists = {}
        edges_v = np.linspace(-HIST_RANGE, HIST_RANGE, HIST_BINS + 1) * math.sqrt(T)
        edges_w = np.linspace(-HIST_RANGE, HIST_RANGE, HIST_BINS + 1) * math.sqrt(T / I)
        for k, name in enumerate(("v_normal", "v_axial", "omega")):
            edges = edges_v if k < 2 else edges_w
            width = np.diff(edges)
            dens = np.array([r.hist[k] / max(r.acc[K.A_HISTN], 1) / width for r in reps])
            m2 = np.array([r.hmom[k, 0] / max(r.acc[K.A_HISTN], 1) for r in reps])
            m4 = np.array([r.hmom[k, 1] / max(r.acc[K.A_HISTN], 1) for r in reps])
            kurt = m4 / m2 ** 2 - 3.0
            hists[name] = Histogram(edges, dens.mean(axis=0),
                                    dens.std(axis=0, ddof=1) / math.sqrt(len(reps)),
                                    _stats(m2), _stats(kurt))
    if far_bath == "implicit":
        tt = float(ttot.sum())
        diagnostics.update({
            "tracked_points_at_end": [r.tracked for r in reps],
            "fresh_entries_per_unit_time": float(A[:, K.A_FRESH].sum()) / tt,
            "fresh_entries_rejected_fraction": float(A[:, K.A_FRESHREJ].sum())
            / max(float(A[:, K.A_FRESH].sum()), 1),
            "flights_examined_per_fresh_entry": float(A[:, K.A_TRACE].sum())
            / max(float(A[:, K.A_FRESH].sum()), 1),
            "lookback_overflows": int(A[:, K.A_LOOKBACK].sum()),
            "lookback_overflow_fraction": float(A[:, K.A_LOOKBACK].sum())
            / max(float(A[:, K.A_FRESH].sum()), 1),
        })
    profile = None
    if bath:
        n = scene.density
        rmax = _profile_range(box, far_bath == "implicit")
        redges = np.linspace(0, rmax, BATH_BINS + 1)
        if far_bath == "implicit":
            # tracked points plus the Monte Carlo integral of the untracked bath, over
            # the time-integrated area of each annulus (see _bath_implicit.sample_bath)
            dens = np.array([r.bathr[:, 0] / np.maximum(r.barea, 1e-300) / n for r in reps])
        else:
            area = np.pi * np.diff(redges ** 2)
            dens = np.array([r.bathr[:, 0] / max(r.acc[K.A_BATHN], 1) / area / n for r in reps])
        with np.errstate(invalid="ignore", divide="ignore"):
            temp = np.array([r.bathr[:, 1] / r.bathr[:, 0] / T for r in reps])
        xedges = np.linspace(-0.5 * box, 0.5 * box, BOX_BINS + 1)
        sl = box * np.diff(xedges)
        bd = np.array([r.bathx[:, 0] / max(r.acc[K.A_BATHN], 1) / sl / n for r in reps])
        if far_bath == "implicit":
            bd = np.full_like(bd, np.nan)
            bt = np.full_like(bd, np.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            bt = np.array([r.bathx[:, 1] / r.bathx[:, 0] / T for r in reps])
        sq = math.sqrt(len(reps))
        profile = BathProfile(0.5 * (redges[1:] + redges[:-1]), dens.mean(0), dens.std(0, ddof=1) / sq,
                              np.nanmean(temp, 0), np.nanstd(temp, 0, ddof=1) / sq,
                              0.5 * (xedges[1:] + xedges[:-1]), bd.mean(0), bd.std(0, ddof=1) / sq,
                              *_nan_stats(bt, sq))
    reem = None
    if walls == "thermal":
        reem = np.concatenate([r.reem[: int(r.acc[K.A_REEMN])] for r in reps])
    cost = Cost(collisions=ncoll, candidates=int(events), wall_seconds=cost_wall,
                compile_seconds=compile_seconds, cpu_seconds=cost_cpu)
    prov = Provenance.of("md", seed, box=box, walls=walls, far_bath=far_bath, replicas=replicas,
                         collisions=collisions,
                         collapse_speed=vc, burn_in=burn_in)
    est, error_bars, warnings = {}, {}, []
    for name, values, num, den, scale in (
            ("gamma_T", gT, K.A_V2, K.A_TIME, 0.5 / T), ("gamma_R", gR, K.A_W2, K.A_TIME, I / T),
            ("gamma_normal", gN, K.A_VN2, K.A_TIME, 1.0 / T), ("gamma_axial", gA, K.A_VA2, K.A_TIME, 1.0 / T),
            ("recollision_fraction", recoll, K.A_RECOLL, K.A_COLL, 1.0),
            ("contact_time_fraction", contact, K.A_CONTACT, K.A_TIME, 1.0),
            ("hops_per_collision", reg, K.A_REG, K.A_COLL, 1.0)):
        blk = [_blocking_error(r.snapshots, _SERIES_COLS.index(num), _SERIES_COLS.index(den), scale)
               for r in reps] if all(hasattr(r, "snapshots") for r in reps) else []
        est[name], error_bars[name], warn = _error_bar(name, values, blk)
        warnings.extend(warn)
    return MDResult(scene=scene, gamma_T=est["gamma_T"], gamma_R=est["gamma_R"], cost=cost, provenance=prov,
                    box=box, walls=walls, far_bath=far_bath, collapse_speed=vc, burn_in=burn_in,
                    recollision_fraction=est["recollision_fraction"],
                    contact_time_fraction=est["contact_time_fraction"],
                    hops_per_collision=est["hops_per_collision"], gamma_normal=est["gamma_normal"],
                    gamma_axial=est["gamma_axial"],
                    bath=profile, histograms=hists, reemitted=reem, diagnostics=diagnostics,
                    replica_gamma_T=gT, replica_gamma_R=gR, error_bars=error_bars,
                    warnings=tuple(warnings))


#: Accumulator columns kept after each production stretch (for the blocking errors).
_SERIES_COLS = [K.A_TIME, K.A_V2, K.A_W2, K.A_VN2, K.A_VA2, K.A_COLL, K.A_RECOLL, K.A_CONTACT, K.A_REG]


def _blocking_error(snapshots, num, den, scale):
    """Blocking standard error of one replica's ratio estimate scale * sum(a) / sum(t).

    ``snapshots`` holds the cumulative accumulators after each production stretch
    (shape (k, len(_SERIES_COLS))); a_k, t_k are the stretch increments of columns
    ``num`` and ``den``. The ratio r = sum a / sum t has, to first order, the variance of
    the mean of z_k = (a_k - r t_k) / mean(t), which Flyvbjerg-Petersen blocking
    (``dsmc.analysis.blocking``, read off by ``blocking_plateau``) estimates with the
    stretches' correlations. Returns (error, degrees_of_freedom, converged); NaN error
    when the series is too short for a plateau (fewer than 32 blocks at every level).
    """
    inc = np.diff(snapshots, axis=0, prepend=0.0)
    a, t = inc[:, num], inc[:, den]
    if t.sum() <= 0.0:
        return math.nan, 0, False
    r = a.sum() / t.sum()
    z = (a - r * t) / t.mean()
    levels = blocking(z)
    vom, level, ok = blocking_plateau(levels)
    if not math.isfinite(vom):
        return math.nan, 0, False
    return scale * math.sqrt(vom), int(levels["n_blocks"][level]) - 1, ok


def _error_bar(name, values, blk):
    """Reported estimate of one quantity and its error bar, by the DSMC's rule
    (:func:`needlebath.stats.choose_error_bar`). The value is the plain mean over
    replicas, whose pooled blocking variance is sum(err_r^2) / R^2."""
    v = np.asarray(values, dtype=float)
    R = v.size
    err_r = float(v.std(ddof=1) / math.sqrt(R)) if R > 1 else math.nan
    errs = [b[0] for b in blk]
    if blk and all(math.isfinite(e) for e in errs):
        err_b = math.sqrt(sum(e * e for e in errs)) / R
        dof_b = sum(b[1] for b in blk)
        conv = all(b[2] for b in blk)
    else:
        err_b, dof_b, conv = math.nan, 0, False
    return choose_error_bar(name, float(v.mean()), err_r, err_b, dof_b, conv, R)


def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times, *, replicas: int = 64, seed: int = 0,
          workers: int = 1, box: float | None = None, walls: str = "thermal",
          collapse_speed: float = DEFAULT_COLLAPSE_SPEED, progress=None,
          far_bath: str | None = None) -> EnsembleRelaxation:
    """Ensemble relaxation gamma_T(t), gamma_R(t) of a needle started from Maxwellians at
    (gamma_T0, gamma_R0) in an equilibrium bath (no burn-in).

    Parameters
    ----------
    scene : Scene
    gamma_T0, gamma_R0 : float
        Initial temperature ratios of the needle (> 0).
    times : array_like
        Non-decreasing times >= 0, units of L sqrt(M/T).
    replicas : int
        Ensemble size (>= 2); replica i uses ``SeedSequence(seed).spawn(replicas)[i]``.
    seed, workers, box, walls, collapse_speed, progress, far_bath
        As in :func:`run`.

    Returns
    -------
    needlebath.result.EnsembleRelaxation
        Ensemble means of M v^2/(2T) and I omega^2/T at ``times`` with standard errors,
        the scene, the ensemble size, the cost (needle collisions and events over the
        ensemble) and the provenance (seed, version, parameters).
    """
    _, replicas, workers, box, vc = _check_inputs(scene, 1, replicas, workers, box, walls, collapse_speed,
                                                  min_replicas=2)
    far_bath = _check_far_bath(far_bath, walls, box)
    g0 = [check_number(name, g, low=0.0, high=1e6) for name, g in (("gamma_T0", gamma_T0),
                                                                   ("gamma_R0", gamma_R0))]
    t = check_times(times)
    t_compile = time.perf_counter()
    _warm_up()
    compile_seconds = time.perf_counter() - t_compile
    t0, c0 = time.perf_counter(), time.process_time()
    T = scene.temperature
    tu = math.sqrt(1.0 / T)  # L sqrt(M/T)
    seeds = np.random.SeedSequence(seed).spawn(replicas)
    eT = np.zeros((replicas, t.size))
    eR = np.zeros((replicas, t.size))
    work = np.zeros((replicas, 2))  # needle collisions, events
    lock = threading.Lock()
    done = [0]

    def one(i):
        bath_seed, needle_seed = seeds[i].spawn(2)
        rep = Replica(scene, box, walls, bath_seed, vc, bath=False, far_bath=far_bath)
        rng = np.random.default_rng(needle_seed)
        vx, vy = rng.normal(0.0, math.sqrt(g0[0] * T), 2)
        om = rng.normal(0.0, math.sqrt(g0[1] * T / scene.inertia))
        rep.set_needle(vx, vy, om)
        for k, tk in enumerate(t):
            rep.advance(10**12, t_stop=tk * tu)
            fs = rep.fs
            eT[i, k] = 0.5 * (fs[K.S_VX] ** 2 + fs[K.S_VY] ** 2) / T
            eR[i, k] = scene.inertia * fs[K.S_OM] ** 2 / T
        work[i] = rep.acc[K.A_COLL], rep.acc[K.A_EVENTS]
        if progress is not None:
            with lock:
                done[0] += 1
                progress(done[0] / replicas)

    if workers == 1:
        for i in range(replicas):
            one(i)
    else:
        with ThreadPoolExecutor(max_workers=min(workers, replicas)) as pool:
            list(pool.map(one, range(replicas)))
    sq = math.sqrt(replicas)
    cost = Cost(collisions=int(work[:, 0].sum()), candidates=int(work[:, 1].sum()),
                wall_seconds=time.perf_counter() - t0, compile_seconds=compile_seconds,
                cpu_seconds=time.process_time() - c0)
    prov = Provenance.of("md", seed, task="relax", replicas=replicas, gamma_T0=g0[0], gamma_R0=g0[1],
                         box=box, walls=walls, collapse_speed=vc, far_bath=far_bath)
    return EnsembleRelaxation(t, eT.mean(0), eR.mean(0), eT.std(0, ddof=1) / sq, eR.std(0, ddof=1) / sq,
                              scene=scene, replicas=replicas, cost=cost, provenance=prov)

