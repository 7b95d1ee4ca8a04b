"""One DSMC replica: its kernel parameters, its starting state drawn from its own stream, and
its run in chunks (burn-in, then measurement), or its contribution to an ensemble relaxation.
Either collision operator: the contact kernels (:mod:`needlebath.dsmc.contact`) or the
encounter kernels (:mod:`needlebath.dsmc.encounter`)."""

from __future__ import annotations

import math
import threading
import time as _time
from typing import NamedTuple

import numpy as np

from needlebath._rng import maxwellian_start, seed_states
from needlebath.dsmc import contact, encounter
from needlebath.scene import M, InputError, Scene

__all__ = ["ReplicaArrays", "ReplicaRun", "kernel_params", "frozen_arg", "private", "initial_state", "warm", "run_replica", "relax_replicas", "KernelError",
           "CHUNK", "HIST_BINS", "HIST_SPAN"]

#: Collisions per kernel call: bounds the time between progress reports.
CHUNK = 1 << 20
#: Histogram bins and half-widths (in units of sqrt(T/M) for velocities, sqrt(T/I) for omega).
HIST_BINS = 120
HIST_SPAN = 6.0

_compiled = set()
_compile_lock = threading.Lock()


def kernel_params(scene, rate, h, histograms, operator="contact", collapse_speed=0.0, budget=0,
                  collapse="hops", snap_speed=0.0, arrivals=None):
    """The kernels' parameter array (``contact.P_*``, and ``encounter.P_*`` for the encounter
    operator).

    Parameters
    ----------
    scene : Scene
        The scene: density n L^2, m/M, I/(M L^2), restitution alpha, bath temperature T.
    rate : {"exact", "frozen"}
        The waiting times (``frozen`` sets ``P_FROZEN``).
    h : float
        The blocking grid's bin width, in absolute reduced time units (M = L = 1, the scene's T).
    histograms : bool
        Whether histograms are sampled (their spans :data:`HIST_SPAN` sqrt(T/M) and
        sqrt(T/I) are set either way).
    operator : {"contact", "encounter"}
        The collision operator.
    collapse_speed : float
        v_c of the hop regularisation, in sqrt(T/M) (encounter operator).
    budget : int
        Contacts allowed in one encounter (encounter operator).
    collapse : {"hops", "slide"}
        The collapse model (encounter operator).
    snap_speed : float
        v_s of the sliding model, in sqrt(T/M) (encounter operator).
    arrivals : ArrivalProcesses, optional
        The arrival processes (:class:`needlebath.dsmc.arrivals.ArrivalProcesses`), None for
        the equilibrium bath (encounter operator).

    Returns
    -------
    numpy.ndarray
        The float64 parameter array, of ``encounter.PARAM_SIZE`` or ``contact.PARAM_SIZE``;
        speeds converted to absolute units.
    """
    p = np.zeros(encounter.PARAM_SIZE if operator == "encounter" else contact.PARAM_SIZE)
    if operator == "encounter":
        rates = (1.0, 1.0, 0.0, 1.0) if arrivals is None else arrivals.kernel_rates()
        p[encounter.P_FRESH_N], p[encounter.P_FRESH_SD], p[encounter.P_RETURN_N], p[encounter.P_RETURN_SD] = rates
        p[encounter.P_VC] = collapse_speed * math.sqrt(scene.temperature / M)  # as the MD's fp[P_VC]
        p[encounter.P_BUDGET] = budget
        p[encounter.P_COLLAPSE] = encounter.COLLAPSE_MODELS[collapse]
        p[encounter.P_VS] = snap_speed * math.sqrt(scene.temperature / M)
    p[contact.P_N] = scene.density
    p[contact.P_M] = scene.mass_ratio
    p[contact.P_I] = scene.inertia
    p[contact.P_ALPHA] = scene.alpha
    p[contact.P_T] = scene.temperature
    p[contact.P_H] = h
    p[contact.P_FROZEN] = 1.0 if rate == "frozen" else 0.0
    p[contact.P_HIST] = 1.0 if histograms else 0.0
    p[contact.P_VMAX] = HIST_SPAN * math.sqrt(scene.temperature / M)
    p[contact.P_WMAX] = HIST_SPAN * math.sqrt(scene.temperature / scene.inertia)
    return p


#: Words of padding on each side of the arrays that a replica's kernel writes at every
#: flight (its generator state and its needle state): a cache line, so that two threads
#: never write the same line. Rows of one (replicas, 4) state array share lines, and that
#: false sharing made two workers slower than one (1e7 collisions, 2 replicas: 2.0-2.3 s
#: wall and 3.5-4.3 CPU s against 1.2-1.3 s on one worker, measured in one run).
_PAD_WORDS = 8


def private(a):
    """A copy of the 1-D array ``a`` in a buffer of its own, a cache line of padding on
    each side (see ``_PAD_WORDS``).

    Parameters
    ----------
    a : numpy.ndarray
        A 1-D array (a generator state, a needle state).

    Returns
    -------
    numpy.ndarray
        The copy, a view into the padded buffer, of ``a``'s size and dtype.
    """
    buf = np.zeros(a.size + 2 * _PAD_WORDS, dtype=a.dtype)
    out = buf[_PAD_WORDS:_PAD_WORDS + a.size]
    out[:] = a
    return out


def initial_state(rng_state, scene, gamma_T, gamma_R):
    """The kernels' state of a needle drawn from the Maxwellian at (gamma_T, gamma_R) with a
    uniform orientation (:func:`needlebath._rng.maxwellian_start`, from the replica's own
    stream, advanced in place).

    Parameters
    ----------
    rng_state : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    scene : Scene
        The scene (bath temperature T, inertia I).
    gamma_T, gamma_R : float
        The start's temperatures over the bath's.

    Returns
    -------
    numpy.ndarray
        The state (``contact.S_*``, :func:`private`), time and accumulators at zero,
        ``S_THETA0`` = ``S_THETA``.
    """
    st = private(np.zeros(contact.STATE_SIZE))
    st[contact.S_VX], st[contact.S_VY], st[contact.S_OMEGA], st[contact.S_THETA] = maxwellian_start(
        rng_state, scene.temperature, M, scene.inertia, gamma_T, gamma_R)
    st[contact.S_THETA0] = st[contact.S_THETA]
    return st


def frozen_arg(rate):
    """The kernels' compile-time switch: None for the exact thinning, 1 for the frozen rate.

    Parameters
    ----------
    rate : {"exact", "frozen"}
        The waiting times.

    Returns
    -------
    int or None
        None for ``exact``, 1 otherwise.
    """
    return None if rate == "exact" else 1


def warm(rate, relax=False, operator="contact") -> float:
    """Compile (or load from the cache) the kernel for ``rate`` and ``operator``; seconds it took.

    Parameters
    ----------
    rate : {"exact", "frozen"}
        The waiting times.
    relax : bool
        The relaxation kernel instead of the stationary one.
    operator : {"contact", "encounter"}
        The collision operator.

    Returns
    -------
    float
        Wall seconds of the first call of the kernel (0 when this process already warmed it).
    """
    key = (rate, relax, operator)
    with _compile_lock:
        if key in _compiled:
            return 0.0
        t0 = _time.perf_counter()
        scene = Scene(0.5)
        rng = seed_states(0, 1)[0].copy()
        st = initial_state(rng, scene, 1.0, 1.0)
        p = kernel_params(scene, rate, 1.0, True, operator, 0.01, 10)
        if operator == "encounter":
            if relax:
                out = np.zeros((4, 1))
                encounter.relax_replica(st, rng, p, np.zeros(1), out[0], out[1], out[2], out[3], encounter.new_tally())
            else:
                encounter.run_chunk(st, rng, p, *contact.new_arrays(4), encounter.new_tally(), 1, math.inf)
        elif relax:
            out = np.zeros((4, 1))
            contact.relax_replica(st, rng, p, np.zeros(1), out[0], out[1], out[2], out[3], frozen_arg(rate))
        else:
            contact.run_chunk(st, rng, p, *contact.new_arrays(4), 1, math.inf, frozen_arg(rate))
        _compiled.add(key)
        return _time.perf_counter() - t0


class ReplicaArrays(NamedTuple):
    """The accumulators one replica's kernel writes (``dsmc.contact.new_arrays``, and the
    encounter tallies)."""

    acc: np.ndarray
    """Time integrals (``contact.A_*``): E_T/T, E_R/T and their squares times the flight
    durations, the total time."""
    counts: np.ndarray
    """Event counters (``contact.C_*``): collisions, thinning candidates, samples, errors."""
    blocks: np.ndarray
    """Blocking accumulators of E_T and E_R on the uniform time grid, shape (NSERIES,
    NLEVELS, BLOCK_FIELDS)."""
    hist: np.ndarray
    """Histogram counts of v.u_perp, v.u and omega at the grid times, shape (3, bins)."""
    hmom: np.ndarray
    """Their first two moments, shape (3, 2)."""
    tally: np.ndarray | None
    """Encounter tallies (``encounter.X_*``); None for the contact operator."""


class ReplicaRun(NamedTuple):
    """What :func:`run_replica` returns."""

    arrays: ReplicaArrays
    """The measurement's accumulators (burn-in excluded)."""
    burn_in_collisions: int
    """Collisions of the burn-in."""
    burn_in_time: float
    """Simulated time of the burn-in (absolute units)."""
    cpu_seconds: float
    """CPU seconds of this replica's thread."""
    burn_in_capped: int
    """Encounters capped at the contact budget during the burn-in (encounter operator)."""


class KernelError(InputError):
    """The kernel could not draw a flight (non-finite state, runaway thinning)."""


def _kernel_check(counts, scene, index, phase):
    code = int(counts[contact.C_ERROR])
    if code == 0:
        return
    what = ("the needle's state became non-finite (NaN or inf)" if code == contact.ERR_NONFINITE else
            f"a free flight needed more than {contact.MAX_CANDIDATES:.0e} thinning candidates")
    raise KernelError(f"DSMC stopped in replica {index} ({phase}): {what}; the scene (n L^2 = "
                      f"{scene.density:.3g}, m/M = {scene.mass_ratio:.3g}, I/(ML^2) = {scene.inertia:.3g}, "
                      f"T = {scene.temperature:.3g}) is outside what the kernel can represent")



def run_replica(rng_state, scene, params, frozen, collisions, burn_time, burn_collisions, burn_expected, start,
                index, tracker, operator="contact"):
    """Burn-in, then ``collisions`` collisions, in chunks.

    The burn-in lasts exactly ``burn_time`` (absolute time units) when ``burn_collisions``
    is None, else ``burn_collisions`` collisions. Chunks bound the time between two reports
    to ``tracker`` (slot ``index``: burn-in collisions, up to ``burn_expected``, plus
    measured ones), where the replica also learns that the run was stopped.

    Parameters
    ----------
    rng_state : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    scene : Scene
        The scene.
    params : numpy.ndarray
        The kernels' parameters (:func:`kernel_params`).
    frozen : int or None
        :func:`frozen_arg` of the rate.
    collisions : int
        Collisions measured after the burn-in.
    burn_time : float
        Burn-in time, in absolute reduced time units (M = L = 1, the scene's T).
    burn_collisions : int or None
        Burn-in in collisions instead of time (None: ``burn_time``).
    burn_expected : int
        The burn-in collisions the tracker counts on.
    start : (float, float)
        The start's (gamma_T, gamma_R).
    index : int
        The replica's index, its tracker slot and the name in error messages.
    tracker : needlebath.parallel.Tracker
        Progress and the stop flag.
    operator : {"contact", "encounter"}
        The collision operator.

    Returns
    -------
    ReplicaRun
        The measurement's accumulators (:class:`ReplicaArrays`), the burn-in's collisions
        and time, the CPU seconds and the encounters capped in the burn-in.

    Raises
    ------
    KernelError
        When the kernel cannot draw a flight.
    """
    t_cpu = _time.thread_time()
    st = initial_state(rng_state, scene, *start)
    nbins = HIST_BINS if params[contact.P_HIST] != 0.0 else 1  # no histogram memory unless sampled
    is_encounter = operator == "encounter"

    def fresh():
        return ReplicaArrays(*contact.new_arrays(nbins), encounter.new_tally() if is_encounter else None)

    def step(a, chunk, max_time):
        """At most ``chunk`` collisions (an encounter is finished: it may make a few more);
        returns the collisions made."""
        if is_encounter:
            return encounter.run_chunk(st, rng_state, params, a.acc, a.counts, a.blocks, a.hist, a.hmom, a.tally, chunk,
                               max_time)
        return contact.run_chunk(st, rng_state, params, a.acc, a.counts, a.blocks, a.hist, a.hmom, chunk, max_time, frozen)

    arrays = fresh()
    if burn_collisions is None:
        # the kernel cuts the last flight at burn_time exactly (see contact.run_chunk)
        while st[contact.S_TIME] < burn_time:
            tracker.check()
            step(arrays, CHUNK, burn_time)
            _kernel_check(arrays.counts, scene, index, "burn-in")
            tracker.update(index, min(int(arrays.counts[contact.C_COLL]), burn_expected))
    else:
        while arrays.counts[contact.C_COLL] < burn_collisions:
            tracker.check()
            step(arrays, min(CHUNK, burn_collisions - int(arrays.counts[contact.C_COLL])), math.inf)
            _kernel_check(arrays.counts, scene, index, "burn-in")
            tracker.update(index, min(int(arrays.counts[contact.C_COLL]), burn_expected))
    burned = int(arrays.counts[contact.C_COLL])
    burned_time = float(st[contact.S_TIME])
    burn_capped = int(arrays.tally[encounter.X_CAPPED]) if is_encounter else 0
    burn_expected = tracker.done[index]
    st[contact.S_TIME] = 0.0
    st[contact.S_BINFILL] = st[contact.S_BINT] = st[contact.S_BINR] = 0.0
    st[contact.S_THETA0] = st[contact.S_THETA]
    arrays = fresh()
    left = collisions
    while left > 0:
        tracker.check()
        done = step(arrays, min(CHUNK, left), math.inf)
        _kernel_check(arrays.counts, scene, index, "measurement")
        left -= done
        tracker.update(index, burn_expected + collisions - max(left, 0))
    return ReplicaRun(arrays, burned, burned_time, _time.thread_time() - t_cpu, burn_capped)


def relax_replicas(states, indices, scene, params, frozen, t_abs, start, operator, tracker, slot):
    """Add one batch of replicas of an ensemble relaxation to fresh ensemble sums.

    Replica i starts from the Maxwellian at ``start`` drawn from ``states[i]`` and adds
    E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 at the sorted times ``t_abs`` (absolute units).

    Parameters
    ----------
    states : numpy.ndarray
        Generator states of all replicas, shape (replicas, 4), uint64 (copied, not advanced).
    indices : iterable of int
        The batch's replicas.
    scene : Scene
        The scene.
    params : numpy.ndarray
        The kernels' parameters (:func:`kernel_params`).
    frozen : int or None
        :func:`frozen_arg` of the rate (contact operator).
    t_abs : numpy.ndarray
        Sorted times, in absolute reduced time units (M = L = 1, the scene's T).
    start : (float, float)
        The start's (gamma_T, gamma_R).
    operator : {"contact", "encounter"}
        The collision operator.
    tracker : needlebath.parallel.Tracker
        Progress and the stop flag.
    slot : int
        The batch's tracker slot, advanced by the batch's size at its end.

    Returns
    -------
    tuple
        (sums of shape (4, len(t_abs)), collisions, candidates, encounter tallies or None).

    Raises
    ------
    KernelError
        When a replica's flight cannot be drawn.
    """
    sums = np.zeros((4, t_abs.size))
    coll = cand = 0
    tally = encounter.new_tally() if operator == "encounter" else None
    for i in indices:
        tracker.check()
        rng = private(states[i])
        st = initial_state(rng, scene, *start)
        if operator == "encounter":
            c, nc = encounter.relax_replica(st, rng, params, t_abs, sums[0], sums[1], sums[2], sums[3], tally)
        else:
            c, nc = contact.relax_replica(st, rng, params, t_abs, sums[0], sums[1], sums[2], sums[3], frozen)
        if c < 0:
            raise KernelError(f"DSMC relax stopped in replica {i}: a free flight could not be drawn "
                              f"(non-finite state or runaway thinning) for n L^2 = {scene.density:.3g}, "
                              f"m/M = {scene.mass_ratio:.3g}, I/(ML^2) = {scene.inertia:.3g}")
        coll += c
        cand += nc
    tracker.update(slot, len(indices))
    return sums, coll, cand, tally
