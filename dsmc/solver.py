"""Public DSMC entry points: :func:`run` (stationary temperatures, error bars, histograms)
and :func:`relax` (ensemble relaxation from given temperatures), with either collision
operator: ``contact`` (rung 2 of the ladder, the paper's Boltzmann equation, kernels in
:mod:`needlebath.dsmc.contact`) or ``encounter`` (rung 3, its exact dilute limit: the whole
two-body encounter with a fresh point, :mod:`needlebath.dsmc.encounter`).

Units: reduced, M = L = k_B = 1; velocities in L/time, omega in 1/time with time in the
absolute reduced unit; times given to and reported by this module are in units of
L sqrt(M/T) (identical when T = 1). The collision rate density is n |g| dlambda.
"""

from __future__ import annotations

import math
import time as _time
from typing import NamedTuple

import numpy as np

from needlebath._contact import DEFAULT_SNAP_SPEED, default_collapse_speed
from needlebath._rng import replica_streams, seed_states
from needlebath.arrival_measures import arrival_measures
from needlebath.dsmc import contact
from needlebath.dsmc.arrivals import Arrivals, at_rest, needs_pilot
from needlebath.dsmc.arrivals import solve as solve_processes
from needlebath.dsmc import encounter
from needlebath.dsmc import plan
from needlebath.dsmc import replica
from needlebath.dsmc.results import AutocorrelationTime, DSMCRelaxation, DSMCResult, EncounterResult
from needlebath.limits import (MAX_COLLISIONS, MAX_REPLICAS, check_collapse_speed, check_count, check_progress,
                               check_seed, check_start, check_times, check_workers)
from needlebath.parallel import Tracker, replica_map
from needlebath.result import Cost, Estimate, Provenance
from needlebath.scene import L, M, InputError, Scene, check_number
from needlebath.stats import blocking_from_levels, blocking_plateau, choose_error_bar, histogram, replica_estimate

__all__ = ["run", "relax", "RATES", "OPERATORS", "MAX_CONTACT_BUDGET", "MAX_RUN_REPLICAS"]

#: Rate methods: the exact thinning, and the paper's frozen-rate approximation.
RATES = ("exact", "frozen")
#: Collision operators: ``contact`` (the paper's single-contact Boltzmann equation) and
#: ``encounter`` (its exact dilute limit: every contact of a two-body encounter).
OPERATORS = ("contact", "encounter")
#: Largest contact budget of one encounter accepted (a capped encounter costs that many
#: contacts, ~1e-7 s each).
MAX_CONTACT_BUDGET = 10**9
#: Replicas of :func:`run` (each keeps its own blocking accumulator, ~6 kB, until the
#: analysis: 1e4 replicas ~ 60 MB); :func:`relax` takes up to ``limits.MAX_REPLICAS``.
MAX_RUN_REPLICAS = 10_000
#: Base time bin of the blocking grid, in mean free times (finer when histograms are
#: sampled at the grid times; coarser bins cost less: a bin boundary is a branch and a push).
BIN_FREE_TIMES = 8.0
BIN_FREE_TIMES_HISTOGRAMS = 2.0
#: Replicas per relax task (the unit of work of a thread, and of the ensemble sums).
RELAX_BATCH = 64
#: The fed rung's pilot runs, which measure the needle's speed distribution that the
#: arrival processes are solved over (``dsmc.arrivals``): PILOT_ROUNDS rounds of a
#: fixed-point iteration, each this share of the run's collisions, at least
#: PILOT_MIN_COLLISIONS per replica. Its error enters the solved
#: processes only through the curvature of the entry rates in |V|, far below the
#: measures' error bars (tests/test_fed_encounter.py holds the measures to their targets).
PILOT_SHARE = 0.2
PILOT_ROUNDS = 2
PILOT_MIN_COLLISIONS = 20_000
#: The pilot of :func:`relax` (a stationary run in the fed bath): collisions and replicas.
RELAX_PILOT_COLLISIONS = 400_000
RELAX_PILOT_REPLICAS = 8


def _check_common(scene, replicas, seed, workers, rate, progress, operator="contact"):
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a needlebath.Scene, got {type(scene).__name__}")
    replicas = check_count("replicas", replicas, 1, MAX_REPLICAS)
    seed = check_seed(seed)
    workers = check_workers(workers)
    if rate not in RATES:
        raise InputError(f"rate must be one of {', '.join(RATES)}, got {rate!r}")
    if operator not in OPERATORS:
        raise InputError(f"operator must be one of {', '.join(OPERATORS)}, got {operator!r}")
    if operator == "encounter" and rate == "frozen":
        raise InputError("rate='frozen' approximates the contact operator's free flights; the encounter "
                         "operator has none (its waits are exact): use rate='exact'")
    check_progress(progress)
    return replicas, seed, workers


def _encounter_options(scene, operator, collapse_speed, contact_budget, collapse=None, snap_speed=None):
    """(collapse model, v_c, v_s, contact budget) of the encounter operator; refuses them
    with the contact one, and each speed with the other model."""
    if operator != "encounter":
        for name, value in (("collapse_speed", collapse_speed), ("contact_budget", contact_budget),
                            ("collapse", collapse), ("snap_speed", snap_speed)):
            if value is not None:
                raise InputError(f"{name} applies to operator='encounter' only (the contact operator has "
                                 "one contact per collision)")
        return "hops", 0.0, 0.0, 0
    if collapse is None:
        collapse = "hops" if collapse_speed is not None else "slide"
    if collapse not in encounter.COLLAPSE_MODELS:
        raise InputError(f"collapse must be one of {tuple(encounter.COLLAPSE_MODELS)}, got {collapse!r}")
    budget = encounter.DEFAULT_CONTACT_BUDGET if contact_budget is None else \
        check_count("contact_budget", contact_budget, 1, MAX_CONTACT_BUDGET)
    if collapse == "slide":
        if collapse_speed is not None:
            raise InputError("collapse_speed is the hop floor of collapse='hops'; collapse='slide' takes "
                             "snap_speed")
        # at alpha = 0 no bounce is left to snap: v_s = 0 is allowed there
        vs = check_collapse_speed(DEFAULT_SNAP_SPEED if snap_speed is None else snap_speed,
                                  scene.alpha if scene.alpha > 0.0 else 1.0, "snap_speed")
        return collapse, 0.0, vs, budget
    if snap_speed is not None:
        raise InputError("snap_speed belongs to collapse='slide'; collapse='hops' takes collapse_speed")
    if collapse_speed is None:
        collapse_speed = default_collapse_speed(scene.alpha, scene.mass_ratio)
    vc = check_collapse_speed(collapse_speed, scene.alpha)
    return collapse, vc, 0.0, budget


def _arrivals_option(operator, arrivals):
    """The fed arrivals (:class:`Arrivals`, or a dict of its fields), encounter operator only;
    None: the equilibrium bath."""
    if arrivals is None:
        return None
    if operator != "encounter":
        raise InputError("arrivals feed the encounter operator only (operator='encounter')")
    return Arrivals.from_dict(arrivals)


def speed_distribution(tally):
    """The needle's time-weighted speed distribution from summed encounter tallies
    (``encounter.X_SPEED_TIME``, ``X_SPEED_SUM``); empty bins dropped.

    Parameters
    ----------
    tally : ndarray, shape (encounter.TALLY_SIZE,)
        Encounter tallies (summed over replicas).

    Returns
    -------
    (speeds, weights) : ndarray, ndarray
        |V| / sqrt(T/M) at each bin's mean, and the time spent there (absolute units).
    """
    t = tally[encounter.X_SPEED_TIME:encounter.X_SPEED_TIME + encounter.SPEED_BINS]
    sv = tally[encounter.X_SPEED_SUM:encounter.X_SPEED_SUM + encounter.SPEED_BINS]
    keep = t > 0
    return sv[keep] / t[keep], t[keep]


def _fed_processes(scene, feed, seed, replicas, collisions, workers, progress, burn_time, burn_collisions, burn_each,
                   g0, h, model, vc, vs, budget):
    """The arrival processes that reproduce the targets ``feed`` (:func:`needlebath.dsmc.arrivals.solve`):
    PILOT_ROUNDS pilot runs, the first at the processes of a needle at rest, each next at the
    processes solved over the needle's speed distribution of the one before (a fixed-point
    iteration: the distribution depends on the processes), from the replicas' streams 1, 2,
    ... (:func:`needlebath._rng.replica_streams`; the production draws stream 0).
    Returns (processes, pilot collisions, pilot CPU seconds); no pilot where the processes
    do not depend on the distribution (:func:`needlebath.dsmc.arrivals.needs_pilot`)."""
    processes = at_rest(feed)
    if not needs_pilot(feed):
        return processes, 0, 0.0
    streams = replica_streams(seed, replicas, 1 + PILOT_ROUNDS)
    per = max(PILOT_MIN_COLLISIONS, int(collisions * PILOT_SHARE) // replicas)
    tracker = Tracker(replicas, PILOT_ROUNDS * replicas * (per + burn_each), progress,
                      workers == 1 or replicas == 1)
    done, cpu = 0, 0.0
    for k in range(PILOT_ROUNDS):
        params = replica.kernel_params(scene, "exact", h, False, "encounter", vc, budget, model, vs, processes)

        def task(i, params=params, k=k):
            return replica.run_replica(replica.private(streams[i, 1 + k].copy()), scene, params, None, per, burn_time,
                                 burn_collisions, burn_each, g0, i, _Offset(tracker, k * (per + burn_each)),
                                 "encounter")

        outs = list(replica_map(task, range(replicas), workers, tracker))
        tally = np.array([o.arrays.tally for o in outs]).sum(0)
        processes = solve_processes(feed, *speed_distribution(tally), scene)
        done += int(sum(o.arrays.counts[contact.C_COLL] for o in outs))
        cpu += float(sum(o.cpu_seconds for o in outs))
    return processes, done, cpu


class _Offset:
    """A tracker seen by one pilot round: its replicas' work is counted after ``offset``
    units of the rounds before."""

    def __init__(self, tracker, offset):
        self.tracker, self.offset = tracker, offset

    @property
    def done(self):
        return [d - self.offset for d in self.tracker.done]

    def check(self):
        self.tracker.check()

    def update(self, slot, done):
        self.tracker.update(slot, self.offset + done)


def _scaled(progress, lo, hi):
    """A progress callback mapping 0..1 onto lo..hi of ``progress`` (None stays None)."""
    return None if progress is None else (lambda x: progress(lo + (hi - lo) * x))


class _BurnIn(NamedTuple):
    """The burn-in of every replica of :func:`run`."""

    time: float
    """Its duration (absolute time units; the expected one when given in collisions)."""
    collisions: int | None
    """Its collisions when given so, else None (a burn-in in time)."""
    rule: str
    """How it was chosen."""
    expected: float
    """Collisions it is expected to take (``plan.check_feasible``)."""


def _start(burn_plan, start):
    """(gamma_T0, gamma_R0) of the initial Maxwellian and the rule that chose them: the
    plan's (the stationary Gaussian theory) or the given pair."""
    if start is None:
        g0 = tuple(float(x) for x in burn_plan["start"])
        return g0, "stationary Gaussian theory" if burn_plan["start"] != (1.0, 1.0) else "bath temperature"
    if isinstance(start, (str, bytes)) or not hasattr(start, "__len__") or len(start) != 2:
        raise InputError(f"start must be a pair (gamma_T0, gamma_R0), got {start!r}")
    return check_start(*start, names=("start gamma_T", "start gamma_R")), "given"


def _burn_in(scene, operator, burn_plan, burn_in_time, burn_in_collisions, time_unit) -> _BurnIn:
    """The burn-in of :func:`run` from its arguments (at most one given) or the plan's
    default, checked for feasibility."""
    burn_collisions = None
    if burn_in_time is not None and burn_in_collisions is not None:
        raise InputError("give burn_in_time or burn_in_collisions, not both")
    if burn_in_time is None and burn_in_collisions is None:
        burn_time = burn_plan["time"]
        rule = (f"{plan.BURN_IN_RELAXATION_TIMES:g} x max(slowest decay time of the linearised Gaussian "
                f"energy balance, sqrt(I/(gamma_R T))), at least {plan.MIN_BURN_IN_COLLISIONS} collisions, "
                "per replica") if operator == "contact" else (
                f"{plan.BURN_IN_RELAXATION_TIMES:g} x the slowest decay time of the linearised Gaussian energy "
                f"balance (contact theory), at least {plan.MIN_BURN_IN_COLLISIONS} collisions, per replica")
    elif burn_in_time is not None:
        burn_time = time_unit * check_number("burn_in_time", burn_in_time, low=0.0, low_open=False,
                                             unit="L sqrt(M/T)")
        rule = "given time"
    else:
        burn_collisions = check_count("burn_in_collisions", burn_in_collisions, 0, plan.MAX_BURN_IN_COLLISIONS)
        burn_time = burn_collisions / burn_plan["nu"]  # its expected duration, for the feasibility check
        rule = "given collisions"
    return _BurnIn(burn_time, burn_collisions, rule, plan.check_feasible(scene, burn_plan, burn_time, operator))


def _gamma_estimates(outs, acc, counts, t_run, time_unit, replicas):
    """gamma_T, gamma_R with the error bars of the one rule, their error-bar notes and
    warnings, the autocorrelation times and the replicas' own values."""
    g_t = acc[:, contact.A_ET] / t_run
    g_r = 2.0 * acc[:, contact.A_ER] / t_run
    by_replicas = {"gamma_T": replica_estimate(g_t, t_run), "gamma_R": replica_estimate(g_r, t_run)}
    auto = _autocorrelation(outs, acc, t_run, time_unit, float(counts[:, contact.C_COLL].sum() / t_run.sum()))
    estimates, error_bars, warnings = {}, {}, []
    for name in ("gamma_T", "gamma_R"):
        rep, a = by_replicas[name], auto[name]
        est, info, warn = choose_error_bar(name, rep.value, rep.error, a.error_blocking, a.degrees_of_freedom,
                                           a.converged, replicas)
        estimates[name] = est
        error_bars[name] = info
        warnings.extend(warn)
    return estimates, error_bars, warnings, auto, g_t, g_r


def run(scene: Scene, collisions: int, *, replicas: int = 4, seed: int = 0, workers: int | None = 1,
        rate: str = "exact", operator: str = "contact", histograms: bool = False, progress=None,
        start: tuple[float, float] | None = None, burn_in_time: float | None = None,
        burn_in_collisions: int | None = None, collapse_speed: float | None = None, contact_budget: int | None = None,
        collapse: str | None = None, snap_speed: float | None = None, arrivals: Arrivals | None = None) -> DSMCResult:
    """Stationary gamma_T, gamma_R of the needle by DSMC of the homogeneous Boltzmann equation.

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio m/M, inertia I/(M L^2), bath density n L^2, temperature T.
    collisions : int
        Total collisions (needle-point contacts that are not hops) over all replicas after
        burn-in, split evenly; with the encounter operator a replica finishes the encounter
        that reaches its share.
    replicas : int
        Independent replicas (<= 10000); replica i draws from
        ``SeedSequence(seed).spawn(replicas)[i]``.
    seed : int
        Root seed (non-negative).
    workers : int or None
        Threads running replicas in parallel (None: all cores this process may use).
        Results do not depend on it.
    rate : {"exact", "frozen"}
        "exact": Lewis-Shedler thinning of the time-dependent collision rate (default).
        "frozen": the paper's approximation (waiting time from the rate at the start of
        the flight); its error depends on the density. Contact operator only.
    operator : {"contact", "encounter"}
        "contact" (default): the paper's Boltzmann equation, one contact with a fresh point
        per collision. "encounter": its exact dilute limit, every contact of the two-body
        encounter with a point entering the needle's disk (:mod:`needlebath.dsmc.encounter`);
        returns an :class:`EncounterResult`.
    histograms : bool
        Also sample v.u_perp, v.u and omega at uniform grid times (costs ~10 %).
    progress : callable or None
        Called with the fraction done (0..1, burn-in included) from the calling thread.
    start : (gamma_T0, gamma_R0) or None
        Temperatures of the initial Maxwellian (default: the Gaussian theory's stationary
        ones, :func:`needlebath.dsmc.plan.burn_in_plan`).
    burn_in_time : float or None
        Simulated time discarded at the start of each replica, in units of L sqrt(M/T);
        averaging starts exactly there.
    burn_in_collisions : int or None
        Or: collisions discarded at the start of each replica. At most one of the two;
        neither (default): the plan's burn-in time (10 slowest relaxation times of the
        linearised Gaussian energy balance or rotation times, at least 1000 collisions).
        Burn-ins estimated above 1e9 collisions per replica are refused with an
        InputError naming the reason.
    collapse_speed : float or None
        Encounter operator, ``collapse="hops"`` only: v_c of the hop regularisation, units
        of sqrt(T/M) (> 0 when alpha < 1; None: the MD's default,
        ``needlebath._contact.default_collapse_speed(alpha, m/M)``).
    contact_budget : int or None
        Encounter operator only: contacts allowed in one encounter (None:
        ``encounter.DEFAULT_CONTACT_BUDGET``); an encounter that reaches it is ended there
        and counted in ``capped_encounters``.
    collapse : {"slide", "hops"} or None
        Encounter operator only: how a sustained contact is followed. "slide": the exact
        frictionless sliding phase (``needlebath._contact``, "Sliding phase"). "hops":
        the MD's regularisation, elastic hops at the floor v_c. None (default): "hops"
        when ``collapse_speed`` is given, else "slide".
    snap_speed : float or None
        Encounter operator, ``collapse="slide"`` only: v_s, units of sqrt(T/M): a contact
        leaving the pair separating at alpha g_in <= v_s (0 < alpha < 1) is snapped to
        zero separation (None: ``needlebath._contact.DEFAULT_SNAP_SPEED``; > 0 when
        0 < alpha < 1).
    arrivals : Arrivals, dict or None
        Encounter operator only: feed it the arrivals an MD measured (the *fed* rung,
        :mod:`needlebath.dsmc.arrivals`): fresh and returning points entering as two
        equilibrium fluxes at their own temperatures, solved (over the speed distribution
        of a pilot run, ``PILOT_SHARE`` of the collisions more) so that the rung's own
        arrival measures equal ``arrivals``. None (default): the equilibrium bath, the
        plain encounter limit.

    Returns
    -------
    DSMCResult or EncounterResult
        Error bars: replica standard errors with >= 10 replicas; with fewer, the larger
        of those and the pooled blocking errors (``error_bars``; ``warnings`` when the two
        differ by more than 2x).
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, progress, operator)
    model, vc, vs, budget = _encounter_options(scene, operator, collapse_speed, contact_budget, collapse,
                                               snap_speed)
    feed = _arrivals_option(operator, arrivals)
    if replicas > MAX_RUN_REPLICAS:
        raise InputError(f"replicas must be <= {MAX_RUN_REPLICAS} for run (each keeps its blocking "
                         f"accumulator), got {replicas}; use more collisions per replica instead")
    collisions = check_count("collisions", collisions, replicas, MAX_COLLISIONS)
    if not isinstance(histograms, (bool, np.bool_)):
        raise InputError(f"histograms must be True or False, got {histograms!r}")

    time_unit = math.sqrt(M / scene.temperature) * L  # L sqrt(M/T) in absolute units
    burn_plan = plan.burn_in_plan(scene, operator)
    g0, start_rule = _start(burn_plan, start)
    burn = _burn_in(scene, operator, burn_plan, burn_in_time, burn_in_collisions, time_unit)
    burn_time, burn_collisions, burn_expected = burn.time, burn.collisions, burn.expected
    tau_relax = burn_plan["relaxation_time"]
    scales = plan.time_scales(scene, *burn_plan["start"])
    compile_seconds = replica.warm(rate, operator=operator)
    h = (BIN_FREE_TIMES_HISTOGRAMS if histograms else BIN_FREE_TIMES) / scales["collision_frequency"]
    frozen = replica.frozen_arg(rate)
    states = seed_states(seed, replicas)
    per = [collisions // replicas + (1 if i < collisions % replicas else 0) for i in range(replicas)]
    if histograms and per[-1] < 100:
        raise InputError(f"histograms need at least 100 collisions per replica, got {per[-1]} "
                         f"({collisions} collisions over {replicas} replicas)")
    burn_each = int(math.ceil(burn_expected))
    processes, pilot_collisions, pilot_cpu, share = None, 0, 0.0, 0.0
    if feed is not None:
        extra = PILOT_ROUNDS * PILOT_SHARE
        share = extra / (1.0 + extra) if needs_pilot(feed) else 0.0
        processes, pilot_collisions, pilot_cpu = _fed_processes(
            scene, feed, seed, replicas, collisions, workers, _scaled(progress, 0.0, share), burn_time,
            burn_collisions, burn_each, g0, h, model, vc, vs, budget)
    params = replica.kernel_params(scene, rate, h, histograms, operator, vc, budget, model, vs, processes)
    tracker = Tracker(replicas, collisions + replicas * burn_each, _scaled(progress, share, 1.0),
                      workers == 1 or replicas == 1)

    def task(i):
        return replica.run_replica(replica.private(states[i]), scene, params, frozen, per[i], burn_time,
                                   burn_collisions, burn_each, g0, i, tracker, operator)

    t0 = _time.perf_counter()
    outs = list(replica_map(task, range(replicas), workers, tracker))
    wall = _time.perf_counter() - t0
    if progress is not None:
        progress(1.0)

    acc = np.array([o.arrays.acc for o in outs])          # (R, ACC_SIZE), energies in units of T
    counts = np.array([o.arrays.counts for o in outs])       # (R, COUNT_SIZE)
    t_run = acc[:, contact.A_TIME]
    estimates, error_bars, warnings, auto, g_t, g_r = _gamma_estimates(outs, acc, counts, t_run, time_unit,
                                                                        replicas)

    nu = replica_estimate(counts[:, contact.C_COLL] / t_run * time_unit, t_run)
    burned = np.array([o.burn_in_collisions for o in outs], dtype=float)
    plan_info = {"rule": burn.rule, "expected_collisions": float(burn_expected),
                 "total_collisions": int(burned.sum()), "relaxation_time": tau_relax / time_unit,
                 "relaxation_time_source": burn_plan["source"], "start": list(g0), "start_rule": start_rule}
    burn_in_time_mean = float(np.mean([o.burn_in_time for o in outs])) / time_unit
    given_time = burn_time / time_unit if burn_collisions is None else None
    hist = _histograms(scene, outs, counts) if histograms else None
    collisions_done = int(counts[:, contact.C_COLL].sum())
    events = int(counts[:, contact.C_CAND].sum())
    if operator == "encounter":
        tally = np.array([o.arrays.tally for o in outs]).sum(0)
        encounters, hops = int(tally[encounter.X_HIT]), int(tally[encounter.X_HOPS])
        events += int(tally[encounter.X_CONTACTS])
    else:
        encounters, hops = collisions_done, 0
    cost = Cost(collisions=collisions_done, encounters=encounters, hops=hops, events=events, wall_seconds=wall,
                compile_seconds=compile_seconds, cpu_seconds=float(sum(o.cpu_seconds for o in outs)) + pilot_cpu)
    fields = dict(scene=scene, gamma_T=estimates["gamma_T"], gamma_R=estimates["gamma_R"], cost=cost,
                  autocorrelation_time=auto, burn_in_time=burn_in_time_mean,
                  burn_in_collisions=float(burned.mean()), burn_in_plan=plan_info, histograms=hist,
                  replicas=replicas, rate=rate, workers=workers,
                  replica_gamma_T=g_t, replica_gamma_R=g_r, collision_frequency=nu,
                  error_bars=error_bars, operator=operator)
    if operator == "contact":
        prov = Provenance.of("dsmc", seed, rate=rate, replicas=replicas, collisions=collisions,
                             burn_in_time=given_time, burn_in_collisions=burn_collisions, start=list(g0),
                             operator=operator)
        return DSMCResult(provenance=prov, warnings=tuple(warnings), **fields)
    prov = Provenance.of("dsmc", seed, rate=rate, replicas=replicas, collisions=collisions,
                         burn_in_time=given_time, burn_in_collisions=burn_collisions, start=list(g0),
                         operator=operator,
                         collapse=model, collapse_speed=vc, snap_speed=vs, contact_budget=budget,
                         **({} if feed is None else {"arrivals": feed.to_dict()}))
    enc = _encounter_fields(scene, outs, t_run, time_unit, budget, warnings, model, error_bars)
    enc["diagnostics"]["pilot_collisions"] = pilot_collisions
    return EncounterResult(provenance=prov, warnings=tuple(warnings), collapse=model, collapse_speed=vc,
                           snap_speed=vs, contact_budget=budget, arrivals=None if feed is None else feed.to_dict(),
                           arrival_processes=None if processes is None else processes.to_dict(), **enc, **fields)


def _autocorrelation(outs, acc, t_run, time_unit, rate_coll):
    """Integrated autocorrelation times of E_T and E_R from each replica's blocking
    accumulator, and the blocking error of the time-weighted mean over the replicas."""
    auto = {}
    for q, (name, col, col2, scale) in enumerate((("gamma_T", contact.A_ET, contact.A_ET2, 1.0),
                                                 ("gamma_R", contact.A_ER, contact.A_ER2, 2.0))):
        taus, vars_, weights, conv, dof = [], [], [], True, 0
        for r, o in enumerate(outs):
            levels = blocking_from_levels(o.arrays.blocks[q])
            vom, level, ok = blocking_plateau(levels)
            conv &= ok
            mean = acc[r, col] / t_run[r]
            point_var = acc[r, col2] / t_run[r] - mean ** 2  # time-weighted <E^2> - <E>^2
            if math.isfinite(vom) and point_var > 0:
                # Var(time average) = 2 tau Var(E) / T_run  ->  tau
                taus.append(t_run[r] * vom / (2.0 * point_var))
                vars_.append(vom * scale * scale)
                weights.append(t_run[r])
                dof += int(levels["n_blocks"][level]) - 1
        if taus:
            w = np.array(weights) / np.sum(weights)
            tau = float(np.sum(w * np.array(taus)))
            # blocking error of the time-weighted mean over the replicas
            err_b = math.sqrt(float(np.sum(w * w * np.array(vars_))))
        else:
            tau = err_b = math.nan
        total_time = float(t_run.sum())
        auto[name] = AutocorrelationTime(time=tau / time_unit, collisions=tau * rate_coll,
                                         independent_samples=total_time / (2.0 * tau) if tau > 0 else math.nan,
                                         error_blocking=err_b, converged=bool(conv), degrees_of_freedom=dof)
    return auto


#: The encounter tallies of the arrival measures (needlebath.arrival_measures.TALLIES).
_ARRIVAL_TALLIES = {"entries": encounter.X_ENTRIES, "returning_entries": encounter.X_ENTER_RET, "fresh_energy": encounter.X_EKIN_FRESH,
                    "returning_energy": encounter.X_EKIN_RET, "equilibrium_flux": encounter.X_FLUX,
                    "equilibrium_energy_flux": encounter.X_EFLUX}


def _encounter_fields(scene, outs, t_run, time_unit, budget, warnings, collapse="hops", error_bars=None):
    """The encounter counters of :class:`EncounterResult`, pooled over replicas (appends a
    warning when encounters were capped), and the arrival measures by the MD's estimators
    (:func:`needlebath.arrival_measures.arrival_measures`, replica errors)."""
    tal = np.array([o.arrays.tally for o in outs])  # (R, TALLY_SIZE)
    # replica errors only (no stretches): the rule's warnings, which compare them with blocking
    # errors, have nothing to say here and are not kept
    measures, _ = arrival_measures({k: tal[:, c] for k, c in _ARRIVAL_TALLIES.items()}, None, scene.density,
                                   [], {} if error_bars is None else error_bars)
    hit = tal[:, encounter.X_HIT]
    entries = tal[:, encounter.X_ENTRIES]
    coll = tal[:, encounter.X_COLL]

    def ratio(num, den):
        with np.errstate(divide="ignore", invalid="ignore"):
            return replica_estimate(num / den, den) if den.sum() > 0 else Estimate(math.nan, math.nan)

    capped = int(tal[:, encounter.X_CAPPED].sum())
    if capped:
        warnings.append(f"{capped} of {int(entries.sum())} encounters reached the contact budget of {budget} "
                        "contacts and were ended there (capped_encounters)")
    with np.errstate(divide="ignore", invalid="ignore"):
        overlap = scene.density * t_run / tal[:, encounter.X_DURATION]
    return {
        "entries": int(entries.sum()),
        "contacts_per_encounter": ratio(tal[:, encounter.X_CONTACTS], hit),
        "contacts_per_entry": ratio(tal[:, encounter.X_CONTACTS], entries),
        "recollision_fraction": ratio(tal[:, encounter.X_RECOLL], coll),
        "hops_per_collision": ratio(tal[:, encounter.X_HOPS], coll),
        "slides_per_collision": ratio(tal[:, encounter.X_SLIDES], coll),
        "miss_fraction": ratio(entries - hit, entries),
        "encounter_time": ratio(tal[:, encounter.X_DURATION] / time_unit, entries),
        "overlap_density": replica_estimate(overlap, tal[:, encounter.X_DURATION]),
        "capped_encounters": capped,
        **measures,
        "diagnostics": {
            "suspended_searches": int(tal[:, encounter.X_RESCAN].sum()),
            "not_approaching_contacts": int(tal[:, encounter.X_NOTAPP].sum()),
            "anomalies": int(tal[:, encounter.X_ANOM].sum()),
            "encounter_time_hit": float(tal[:, encounter.X_DURATION_HIT].sum() / time_unit / max(hit.sum(), 1.0)),
            "burn_in_capped_encounters": int(sum(o.burn_in_capped for o in outs)),
            "simulated_time": float(t_run.sum() / time_unit),
            **({"slides": int(tal[:, encounter.X_SLIDES].sum()), "tip_exits": int(tal[:, encounter.X_TIP_EXITS].sum()),
                "lift_offs": int(tal[:, encounter.X_LIFT_OFFS].sum()), "releases": int(tal[:, encounter.X_RELEASES].sum()),
                "slide_time": float(tal[:, encounter.X_SLIDE_TIME].sum() / time_unit / max(tal[:, encounter.X_SLIDES].sum(), 1.0))}
               if collapse == "slide" else {}),
        },
    }


def _histograms(scene, outs, counts):
    """Histograms of v.u_perp, v.u and omega sampled at the uniform grid times, in the units
    of the variable (:func:`needlebath.stats.histogram`): +-6 sqrt(T/M) for velocities,
    +-6 sqrt(T/I) for omega."""
    spans = (replica.HIST_SPAN * math.sqrt(scene.temperature / M),) * 2 + \
            (replica.HIST_SPAN * math.sqrt(scene.temperature / scene.inertia),)
    samples = counts[:, contact.C_SAMPLES]
    return {name: histogram(np.linspace(-span, span, replica.HIST_BINS + 1), [o.arrays.hist[q] for o in outs], samples,
                            [o.arrays.hmom[q] for o in outs])
            for q, (name, span) in enumerate(zip(("v_normal", "v_axial", "omega"), spans))}


def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times, *, replicas: int = 1000,
          seed: int = 0, workers: int | None = 1, rate: str = "exact",
          operator: str = "contact", collapse_speed: float | None = None,
          contact_budget: int | None = None, collapse: str | None = None,
          snap_speed: float | None = None, progress=None, arrivals: Arrivals | None = None) -> DSMCRelaxation:
    """Ensemble relaxation gamma_T(t), gamma_R(t) from Maxwellians at (gamma_T0, gamma_R0).

    Parameters
    ----------
    scene : Scene
    gamma_T0, gamma_R0 : float
        Initial temperature ratios (the needle starts from the Maxwellian at them);
        gamma_T0 > 0, gamma_R0 >= 0.
    times : array_like
        Non-decreasing times >= 0 in units of L sqrt(M/T) (as ``theory.relax``).
    replicas : int
        Ensemble size; replica i draws from ``SeedSequence(seed).spawn(replicas)[i]``.
    seed, workers, rate, operator, collapse_speed, contact_budget, collapse, snap_speed, arrivals
        As in :func:`run` (with ``operator="encounter"`` the ensemble follows the dilute
        limit).
    progress : callable or None
        Called with the fraction of replicas done (0..1) from the calling thread.

    Returns
    -------
    DSMCRelaxation
        A needlebath.result.EnsembleRelaxation: ensemble means of M v^2/(2T) and I omega^2/T at
        ``times`` with standard errors (std over replicas / sqrt(replicas); NaN for one
        replica), plus ``cost`` and ``provenance`` (seed, version, parameters). Memory is
        O(workers x len(times)): the ensemble is summed batch by batch, in batch order
        (so the numbers do not depend on ``workers``).
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, progress, operator)
    model, vc, vs, budget = _encounter_options(scene, operator, collapse_speed, contact_budget, collapse,
                                               snap_speed)
    feed = _arrivals_option(operator, arrivals)
    g0 = check_start(gamma_T0, gamma_R0)
    t = check_times(times)
    time_unit = math.sqrt(M / scene.temperature) * L
    t_abs = t * time_unit
    nu = plan.time_scales(scene, max(g0[0], 1.0), max(g0[1], 1.0))["collision_frequency"]
    expected = replicas * t_abs[-1] * nu
    if expected > MAX_COLLISIONS:
        raise InputError(f"relax would need about {expected:.2g} collisions (replicas x collision "
                         f"frequency x last time), more than {MAX_COLLISIONS:.0e}")
    if t_abs[-1] > 0 and operator == "contact" and g0[1] > 0:
        sc = plan.time_scales(scene, *g0)
        turn = 1.0 / (sc["rotation_time"] * nu)
        if not turn <= plan.MAX_TURN_PER_FLIGHT:
            raise InputError(f"density n L^2 = {scene.density:.3g} is too small: the needle turns ~{turn:.2g} "
                             "rad between collisions, so its orientation at a collision is lost to rounding")
    compile_seconds = replica.warm(rate, relax=True, operator=operator)
    processes, pilot_cpu = None, 0.0
    if feed is not None:
        # the fed bath's processes, solved over a stationary pilot run in that bath
        burn_plan = plan.burn_in_plan(scene, operator)
        burn_each = int(math.ceil(plan.check_feasible(scene, burn_plan, burn_plan["time"], operator)))
        h = BIN_FREE_TIMES / plan.time_scales(scene, *burn_plan["start"])["collision_frequency"]
        replica.warm(rate, operator=operator)
        processes, _, pilot_cpu = _fed_processes(
            scene, feed, seed, RELAX_PILOT_REPLICAS, RELAX_PILOT_COLLISIONS, workers, None, burn_plan["time"], None,
            burn_each, tuple(float(x) for x in burn_plan["start"]), h, model, vc, vs, budget)
    params = replica.kernel_params(scene, rate, 1.0, False, operator, vc, budget, model, vs, processes)
    frozen = replica.frozen_arg(rate)
    states = seed_states(seed, replicas)
    batches = [range(a, min(a + RELAX_BATCH, replicas)) for a in range(0, replicas, RELAX_BATCH)]
    tracker = Tracker(len(batches), replicas, progress, workers == 1 or len(batches) == 1)

    def task(b):
        return replica.relax_replicas(states, batches[b], scene, params, frozen, t_abs, g0, operator, tracker, b)

    total = np.zeros((4, t.size))
    tallies = encounter.new_tally()
    coll = cand = 0
    t0, c0 = _time.perf_counter(), _time.process_time()
    # a bounded window of batches in flight, merged in batch order (the sums do not depend
    # on the number of workers)
    for sums, c, nc, tally in replica_map(task, range(len(batches)), workers, tracker, window=2 * workers):
        total += sums
        coll += c
        cand += nc
        if tally is not None:
            tallies += tally
    wall = _time.perf_counter() - t0
    mean_t = total[0] / replicas
    mean_r = total[2] / replicas
    if replicas > 1:
        # Var = (sum x^2 - R mean^2)/(R - 1); x = E/T is O(1), so no cancellation problem
        var_t = np.maximum(total[1] - replicas * mean_t ** 2, 0.0) / (replicas - 1)
        var_r = np.maximum(total[3] - replicas * mean_r ** 2, 0.0) / (replicas - 1)
        et, er = np.sqrt(var_t / replicas), 2.0 * np.sqrt(var_r / replicas)
    else:
        et = er = np.full(t.size, np.nan)
    if operator == "encounter":
        encounters, hops, events = int(tallies[encounter.X_HIT]), int(tallies[encounter.X_HOPS]), int(cand + tallies[encounter.X_CONTACTS])
    else:
        encounters, hops, events = int(coll), 0, int(cand)
    cost = Cost(collisions=int(coll), encounters=encounters, hops=hops, events=events, wall_seconds=wall,
                compile_seconds=compile_seconds, cpu_seconds=_time.process_time() - c0 + pilot_cpu)
    extra = {} if operator == "contact" else {"collapse": model, "collapse_speed": vc, "snap_speed": vs,
                                              "contact_budget": budget}
    if feed is not None:
        extra["arrivals"] = feed.to_dict()
        extra["arrival_processes"] = processes.to_dict()
    prov = Provenance.of("dsmc", seed, task="relax", rate=rate, replicas=replicas,
                         gamma_T0=g0[0], gamma_R0=g0[1], operator=operator, **extra)
    return DSMCRelaxation(times=t, gamma_T=mean_t, gamma_R=2.0 * mean_r, gamma_T_err=et, gamma_R_err=er,
                          scene=scene, replicas=replicas, rate=rate, operator=operator, cost=cost,
                          provenance=prov)
