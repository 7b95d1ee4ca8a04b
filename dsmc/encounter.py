"""Rung 3 of the ladder: the encounter operator, the exact dilute limit of the explicit bath
(numba kernels).

The ladder: theory (contact operator, Gaussian ansatz) -> ``dsmc`` with the
contact operator (the paper's Boltzmann equation, exact) -> ``dsmc`` with the encounter
operator (this module) -> the explicit MD at bath density n. This rung drops what rung 2
assumes about a collision: that it is a single contact with a fresh thermal point, which
is then forgotten. Here a collision is the whole two-body encounter of the needle with
one fresh point, with every contact it has: the recollisions with the same point, the
chatter of an inelastic collapse and sustained sliding. What it still leaves out, compared
with the MD, are the many-body effects of a finite density (depletion and cooling of the
needle's neighbourhood, overlapping encounters).

Construction (docs/physics.md, "The dilute limit is an encounter operator"). Reduced units
M = L = 1, bath temperature T, point mass m, sd = sqrt(T/m).

* Candidates are fresh thermal points ENTERING the disk of radius L/2 around the needle
  centre (the needle is its diameter, so a point inside cannot change side without a
  contact). For a point velocity u ~ Maxwellian(sd) and needle centre velocity v, the
  entry rate is n L |u - v| (the disk's cross-section is its diameter L whatever the
  direction), so entries arrive at rate n L E|u - v| and the point that enters has
  density ~ |u - v| phi(u); its impact parameter is uniform across the diameter
  perpendicular to u - v.
* Exact thinning: |u - v| <= |v| + |u|, so candidates arrive at the constant rate
  n L (|v| + E|u|), E|u| = sd sqrt(pi/2), with u drawn from the mixture
  ~ (|v| + |u|) phi(u) (weight |v|: Maxwellian; weight E|u|: density ~ |u| phi(u), speed
  sd * chi_3, direction uniform) and accepted with probability |u - v| / (|v| + |u|).
  Between encounters v and omega are constant, so the bound is exact over the whole wait
  and a rejected candidate changes nothing.
* Fed arrivals (the fed rung, :mod:`needlebath.dsmc.arrivals`): the entries come from two
  independent equilibrium fluxes, fresh points (density n_f, thermal speed sd_f) and
  returning points (n_r, sd_r); each one's next entry is drawn by the thinning above and
  the earlier kept (``_next_arrival``). The plain limit is n_f = n, sd_f = sd, n_r = 0 (the
  returning process is then not drawn).
* At the start of each encounter the orientation theta is uniform and independent: in the
  limit n -> 0 the needle turns an unbounded angle between two encounters.
* The encounter follows the two-body motion (both bodies free between contacts, or in
  sustained sliding contact) with the MD's first-contact search and the contact rule of
  :mod:`needlebath._contact`, until the point leaves the disk with no contact ahead: its
  relative path is then a straight line away from a convex disk, so no later contact is
  possible.
* The encounter takes no time on the clock (time is in units of 1/n; the kernel's clock
  runs with the scene's n, so that collision frequencies compare with the contact DSMC's).
  gamma_T, gamma_R are time averages over the waits between encounters (rejected
  candidates' waits included): E_T and E_R are constant during a wait.

The two traps (docs/physics.md, "The dilute limit is an encounter operator"), avoided by construction and caught by the equipartition test
at alpha = 1 (tests/test_encounter.py):

1. Starting from the contact DSMC's sampled contact (lambda uniform, flux |g|) and then
   following recontacts: such a "first" contact may be one the point already had on its
   way in (gamma_R near 0.68 instead of 1 at alpha = 1). Here an encounter starts at the
   entry into the disk, before any contact.
2. Keeping the finite-n rotation between instantaneous encounters (theta turned by omega
   times the wait): the encounter's own duration is then missing from the clock (gamma_T
   about 1.5 % above 1 at alpha = 1, n L^2 = 1). Here theta is redrawn uniform.

Planted in a scratch copy, each trap fails the equipartition test: trap 2 gives
gamma_T = 1.0160(7) at n L^2 = 1 (22 sigma), trap 1 gamma_R = 0.6847(9), gamma_T =
0.9950(10) (4e6 collisions, 16 replicas).

Sustained contact, two collapse models (``collapse``):

* ``COLLAPSE_SLIDE`` (the default of :func:`needlebath.dsmc.run`): the exact frictionless
  sliding phase (:mod:`needlebath._contact`, "Sliding phase"). A contact that leaves zero
  normal separation (alpha = 0, or alpha g_in <= v_s, the snap speed, for 0 < alpha < 1)
  with the face pushing starts a slide, integrated in closed form to its end: a tip exit
  ends the encounter, a lift-off resumes the free flight. No hops.
* ``COLLAPSE_HOPS``: the MD's regularisation: for alpha < 1 no contact leaves the pair
  separating slower than v_c (``collapse_speed``); the bouncing then ends in elastic hops
  of normal speed v_c that converge to the sliding phase as v_c -> 0, encounter by
  encounter and linearly in v_c (tests/test_slide.py).

Each encounter has a budget of contacts; one that reaches it is ended there (the point is
released where it is), counted in ``capped_encounters`` and reported.

Counting. With hops, as the MD's event kernel does (``explicit_md._events.collide``): a
contact is a *hop* (the MD's A_REG) when the regularisation raised it and it arrived slower
than 2 v_c, otherwise a *collision* (A_COLL). With slides, every contact is a collision (the
contact that starts a slide included) and a slide is not one. A collision is a
*recollision* (A_RECOLL) when the point already touched the needle (in this encounter).
``recollision_fraction`` = recollisions / collisions, ``hops_per_collision`` = hops /
collisions and ``slides_per_collision`` = slides / collisions. For 0 < alpha < 1 a collapse
has infinitely many bounces, so the collisions counted grow like log(1/v_s)/log(1/alpha)
per collapse with slides (like log(1/v_c) with hops) and recollision_fraction depends on
the collapse model and its speed, except with slides at alpha = 0 (every contact leaves
zero separation: v_s plays no part) and at alpha = 1 (no collapse). The ``collisions`` of
:func:`needlebath.dsmc.run` are collisions in that sense, as in every method; the
``encounters`` of its cost are the entries with at least one contact.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._contact import (BOUNCE, CONTACT_EPS, RELEASE, SLIDE, TIP_EXIT, chord_exit, contact_impulse,
                                 contact_lever, entry_side, first_contact, release_time, slide_contact, slide_end,
                                 slide_pair_state)
from needlebath._arrivals import next_entry
from needlebath._flux import equilibrium_entry_rates
from needlebath._numba import jit
from needlebath._rng import uniform
from needlebath.dsmc import contact

__all__ = ["run_chunk", "relax_replica", "encounter", "new_tally", "PARAM_SIZE", "DEFAULT_CONTACT_BUDGET"]

L = contact.L
M = contact.M
HALF = 0.5 * L
#: Extra parameters after the contact DSMC's (dsmc.contact.P_*), which the time-grid
#: bookkeeping (kernel._add_flight) reads.
P_VC = contact.PARAM_SIZE          # collapse speed v_c (velocity units), the hop floor of COLLAPSE_HOPS
P_BUDGET = contact.PARAM_SIZE + 1  # contact budget of one encounter
P_COLLAPSE = contact.PARAM_SIZE + 2  # collapse model: COLLAPSE_HOPS or COLLAPSE_SLIDE
P_VS = contact.PARAM_SIZE + 3      # snap speed v_s (velocity units) of COLLAPSE_SLIDE
#: The arrival processes (dsmc.arrivals.ArrivalProcesses.kernel_rates): fresh and returning points,
#: each a density over n and a thermal-speed factor over sqrt(T/m); the plain encounter
#: limit is (1, 1, 0, 1): the returning process is then never drawn.
P_FRESH_N = contact.PARAM_SIZE + 4
P_FRESH_SD = contact.PARAM_SIZE + 5
P_RETURN_N = contact.PARAM_SIZE + 6
P_RETURN_SD = contact.PARAM_SIZE + 7
PARAM_SIZE = contact.PARAM_SIZE + 8
#: Collapse models: elastic hops at the floor v_c (the MD's regularisation), or the exact
#: sliding phase entered below the snap speed v_s (needlebath._contact, "Sliding phase").
COLLAPSE_HOPS = 0
COLLAPSE_SLIDE = 1
COLLAPSE_MODELS = {"hops": COLLAPSE_HOPS, "slide": COLLAPSE_SLIDE}
#: Contacts allowed in one encounter (a capped encounter is counted, never hangs the run).
DEFAULT_CONTACT_BUDGET = 100_000
#: Suspended first-contact searches (MAXIT steps each) allowed in one encounter.
MAX_RESCANS = 1000

# encounter tallies: float64 array (exact integers up to 2^53)
(X_ENTRIES, X_HIT, X_CONTACTS, X_COLL, X_RECOLL, X_HOPS, X_CAPPED, X_DURATION, X_DURATION_HIT,
 X_RESCAN, X_NOTAPP, X_ANOM, X_SLIDES, X_TIP_EXITS, X_LIFT_OFFS, X_SLIDE_TIME, X_RELEASES) = range(17)
# the arrival tallies (needlebath.arrival_measures.TALLIES, entries = X_ENTRIES): entries of
# the returning process, the kinetic energy m u^2/2 of the fresh and of the returning
# entries, and int E|u - V| dt, int E[|u - V| m u^2/2] dt of the equilibrium bath at T over
# the waits (needlebath._flux.equilibrium_entry_rates)
X_ENTER_RET, X_EKIN_FRESH, X_EKIN_RET, X_FLUX, X_EFLUX = range(17, 22)
#: The waits' time at each needle speed |V| / sqrt(T/M), in SPEED_BINS bins of width
#: SPEED_STEP from 0 (the last bin takes every faster speed), and the time-weighted sum of
#: the speeds in each bin: the needle's speed distribution, over which the fed rung solves
#: for the arrivals it must draw (``needlebath.dsmc.arrivals.solve``).
SPEED_BINS = 1000
SPEED_STEP = 0.01
X_SPEED_TIME = 22
X_SPEED_SUM = X_SPEED_TIME + SPEED_BINS
TALLY_SIZE = X_SPEED_SUM + SPEED_BINS

_SQRT_HALF_PI = math.sqrt(0.5 * math.pi)
_TWO_PI = 2.0 * math.pi
_INF = math.inf


def new_tally():
    """Fresh encounter tallies of one replica (float64, see X_*).

    Returns
    -------
    numpy.ndarray
        Zeros, shape (TALLY_SIZE,): the encounter counters, the arrival measures' sums and
        the time and speed sums per speed bin.
    """
    return np.zeros(TALLY_SIZE)


@jit()
def encounter(vx, vy, om, ux, uy, b, th, m, inertia, alpha, vc, budget, tally, collapse=COLLAPSE_HOPS, vs=0.0):
    """One two-body encounter of the needle with a point entering its disk.

    Parameters
    ----------
    vx, vy, om : float
        Needle velocity (L/time) and angular velocity (1/time) at the entry.
    ux, uy : float
        The point's velocity (L/time); u != v.
    b : float
        Impact parameter in [-L/2, L/2] across the diameter perpendicular to u - v (the
        point enters at -sqrt((L/2)^2 - b^2) (u - v)/|u - v| + b e_perp).
    th : float
        Needle orientation at the entry (rad).
    m, inertia, alpha, vc : float
        m/M, I/(M L^2), restitution, collapse speed v_c (the hop floor; COLLAPSE_HOPS only).
    budget : int
        Contacts allowed; the encounter is ended at the budget (counted in X_CAPPED).
    tally : float64 array (TALLY_SIZE,)
        Updated in place (X_* counters; X_ENTRIES and X_HIT are the caller's).
    collapse : int
        COLLAPSE_HOPS: every contact by ``contact_impulse`` (elastic hops at v_c).
        COLLAPSE_SLIDE: by ``slide_contact`` with snap speed ``vs``; a contact left at zero
        normal separation with the face pushing starts the exact sliding phase
        (``slide_end``), which ends at a tip (the encounter is over: the point leaves the
        disk) or in a lift-off (the search for the next contact restarts after
        ``release_time``, as after a RELEASE).
    vs : float
        Snap speed v_s (velocity units), COLLAPSE_SLIDE only.

    Returns
    -------
    (vx, vy, om, ux, uy, contacts, duration, th)
        The needle's and the point's velocities after the encounter, the number of
        contacts (hops included; a slide is not a contact), its duration (time from entry
        to exit of the disk, or to the budget, slides included) and the orientation at the
        end.
    """
    wx = ux - vx
    wy = uy - vy
    w = math.sqrt(wx * wx + wy * wy)
    ex = wx / w
    ey = wy / w
    s = math.sqrt(max(HALF * HALF - b * b, 0.0))
    px = -ex * s - ey * b
    py = -ey * s + ex * b
    side = float(entry_side(px, py, wx, wy, math.cos(th), math.sin(th), om))
    elapsed = 0.0
    contacts = 0
    rescans = 0
    hit = False
    t_start = 0.0  # the search's start: > 0 after a release with zero normal velocity
    while True:
        dvx = ux - vx
        dvy = uy - vy
        t2 = chord_exit(dvx * dvx + dvy * dvy, px * dvx + py * dvy, px * px + py * py - HALF * HALF)
        tc, status = first_contact(px, py, dvx, dvy, th, om, side, t_start, t2, HALF, CONTACT_EPS)
        t_start = 0.0
        if status == 0:
            elapsed += t2
            break
        # both bodies free up to tc (the frame moves with the needle centre)
        px += dvx * tc
        py += dvy * tc
        th += om * tc
        elapsed += tc
        if status == 2:  # suspended after MAXIT steps: resume from here, as the MD does
            tally[X_RESCAN] += 1.0
            rescans += 1
            if rescans > MAX_RESCANS:
                tally[X_CAPPED] += 1.0
                break
            continue
        cs = math.cos(th)
        sn = math.sin(th)
        lam, anomalous = contact_lever(px, py, cs, sn, HALF)
        if anomalous:
            tally[X_ANOM] += 1.0
        nx = -sn
        ny = cs
        g = (vx - ux) * nx + (vy - uy) * ny + lam * om
        if collapse == COLLAPSE_HOPS:
            J, gout, hop, not_approaching = contact_impulse(g, side, lam, alpha, vc, m, inertia)
            outcome = BOUNCE
        else:
            lamdot = dvx * cs + dvy * sn
            J, gout, outcome, not_approaching = slide_contact(g, side, lam, lamdot, om, alpha, vs, m, inertia)
            hop = False
        if not_approaching:
            tally[X_NOTAPP] += 1.0
        vx += J * nx / M
        vy += J * ny / M
        om += lam * J / inertia
        ux -= J * nx / m
        uy -= J * ny / m
        if hop:
            tally[X_HOPS] += 1.0
        else:
            tally[X_COLL] += 1.0
            if hit:
                tally[X_RECOLL] += 1.0
        hit = True
        contacts += 1
        if outcome == SLIDE:
            kind, duration, lam, lamdot, om, dth = slide_end(lam, lamdot, om, m, inertia, HALF)
            tally[X_SLIDES] += 1.0
            tally[X_SLIDE_TIME] += duration
            elapsed += duration
            th += dth
            # the pair's centre of mass moves uniformly (M = 1)
            vx, vy, ux, uy, px, py = slide_pair_state((vx + m * ux) / (1.0 + m), (vy + m * uy) / (1.0 + m), m,
                                                      lam, lamdot, om, th)
            if kind == TIP_EXIT:  # at the rim, moving out: no later contact
                tally[X_TIP_EXITS] += 1.0
                break
            tally[X_LIFT_OFFS] += 1.0
            t_start = release_time(lam, 0.0, om, side)
        elif outcome == RELEASE:
            tally[X_RELEASES] += 1.0
            t_start = release_time(lam, lamdot, om, side)
        if contacts >= budget:
            tally[X_CAPPED] += 1.0
            break
    tally[X_CONTACTS] += contacts
    tally[X_DURATION] += elapsed
    if contacts > 0:
        tally[X_DURATION_HIT] += elapsed
    return vx, vy, om, ux, uy, contacts, elapsed, th


@jit(inline="always")
def _encounter_at_entry(vx, vy, om, ux, uy, returning, m, inertia, alpha, vc, budget, collapse, vs, tally, rng):
    """A fresh orientation and impact parameter, then the encounter; the entry is tallied
    (its process, ``returning`` or fresh, and its kinetic energy m u^2/2)."""
    th = _TWO_PI * uniform(rng)
    b = L * (uniform(rng) - 0.5)
    tally[X_ENTRIES] += 1.0
    e = 0.5 * m * (ux * ux + uy * uy)
    if returning:
        tally[X_ENTER_RET] += 1.0
        tally[X_EKIN_RET] += e
    else:
        tally[X_EKIN_FRESH] += e
    vx, vy, om, ux, uy, contacts, duration, th = encounter(vx, vy, om, ux, uy, b, th, m, inertia,
                                                           alpha, vc, budget, tally, collapse, vs)
    if contacts > 0:
        tally[X_HIT] += 1.0
    return vx, vy, om, contacts


@jit(inline="always")
def _constants(params):
    """The scene's constants as the kernels use them: m/M, I/(M L^2), alpha, v_c, the contact
    budget, the collapse model and v_s, 1/T, and the two arrival processes (fresh, returning):
    each its n_c L^2, thermal speed sd_c and E|u| = sd_c sqrt(pi/2) (sd = sqrt(T/m) for the
    equilibrium bath; n_c = 0: the process is not drawn); last the equilibrium bath's sd."""
    m = params[contact.P_M]
    sd = math.sqrt(params[contact.P_T] / m)
    n = params[contact.P_N]
    sd_f = sd * params[P_FRESH_SD]
    sd_r = sd * params[P_RETURN_SD]
    return (m, params[contact.P_I], params[contact.P_ALPHA], params[P_VC], int(params[P_BUDGET]),
            int(params[P_COLLAPSE]), params[P_VS], 1.0 / params[contact.P_T],
            n * params[P_FRESH_N], sd_f, sd_f * _SQRT_HALF_PI, n * params[P_RETURN_N], sd_r, sd_r * _SQRT_HALF_PI,
            sd)


@jit(inline="always")
def _next_arrival(vx, vy, n_f, sd_f, mean_f, n_r, sd_r, mean_r, rng):
    """The next entry into the disk of a needle moving at (vx, vy) from the two independent
    arrival processes (fresh points: density n_f, thermal speed sd_f; returning: n_r, sd_r):
    each one's next entry (``needlebath._arrivals.next_entry``), the earlier kept. Exact
    because both are Poisson at constant rate until V changes, and the loser's wait is drawn
    afresh after the encounter (memoryless). A process of zero density is not drawn, so the
    equilibrium bath (n_r = 0) draws exactly as the plain encounter limit.
    Returns (wait, ux, uy, candidates, returning) as ``next_entry``, and whether the entry
    is the returning process's."""
    if n_r == 0.0:
        w, ux, uy, c = next_entry(vx, vy, n_f * L, sd_f, mean_f, rng)
        return w, ux, uy, c, False
    w_r, ux_r, uy_r, c_r = next_entry(vx, vy, n_r * L, sd_r, mean_r, rng)
    if n_f == 0.0:
        return w_r, ux_r, uy_r, c_r, True
    w_f, ux_f, uy_f, c_f = next_entry(vx, vy, n_f * L, sd_f, mean_f, rng)
    if c_f < 0 or c_r < 0:
        return math.nan, 0.0, 0.0, -(abs(c_f) + abs(c_r)), False
    if not (w_f < _INF and w_r < _INF):
        return math.nan, 0.0, 0.0, c_f + c_r, False
    if w_f <= w_r:
        return w_f, ux_f, uy_f, c_f + c_r, False
    return w_r, ux_r, uy_r, c_f + c_r, True


@jit(inline="always")
def _tally_wait(vx, vy, wait, m, sd, speed_unit, tally):
    """The arrival denominators and the speed distribution over a wait at velocity (vx, vy):
    the equilibrium bath's entry rate and energy rate times the wait, and the wait's time
    in the bin of |V| / speed_unit (speed_unit = sqrt(T/M))."""
    speed = math.sqrt(vx * vx + vy * vy)
    rate, erate = equilibrium_entry_rates(speed, sd, m)
    tally[X_FLUX] += rate * wait
    tally[X_EFLUX] += erate * wait
    s = speed / speed_unit
    k = int(s / SPEED_STEP)
    if k >= SPEED_BINS or k < 0:
        k = SPEED_BINS - 1
    tally[X_SPEED_TIME + k] += wait
    tally[X_SPEED_SUM + k] += s * wait


@jit()
def run_chunk(state, rng, params, acc, counts, blocks, hist, hmom, tally, max_collisions, max_time):
    """Run encounters until they have made ``max_collisions`` more collisions (contacts
    that are not hops; the encounter that reaches the count is finished), or the time
    reaches ``max_time``; the arrays are those of ``dsmc.contact.run_chunk`` plus ``tally``.

    A wait that would end after ``max_time`` is cut there (its part before ``max_time`` is
    accumulated, the entry is dropped): the entries are a Poisson process of constant
    rate during a wait, so restarting the thinning at ``max_time`` changes nothing in law.
    counts[C_COLL] counts collisions, counts[C_CAND] thinning candidates.
    The orientation in ``state`` is used only by the histogram samples on the time grid:
    after each encounter it is redrawn uniform (the orientation at a typical time of the
    dilute limit is independent of v and omega) and turns at omega during the wait.
    On a non-finite state or a runaway wait, counts[C_ERROR] is set and the kernel returns.

    Parameters
    ----------
    state : numpy.ndarray
        The needle's state (``contact.S_*``, float64), updated in place.
    rng : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    params : numpy.ndarray
        The parameters (``contact.P_*`` and ``P_*``, :func:`needlebath.dsmc.replica.kernel_params`).
    acc, counts, blocks, hist, hmom : numpy.ndarray
        The accumulators of ``dsmc.contact.run_chunk`` (``dsmc.contact.new_arrays``).
    tally : numpy.ndarray
        The encounter tallies (``X_*``, :func:`new_tally`), added to in place.
    max_collisions : int
        Collisions to make in this call (the last encounter is finished).
    max_time : float
        The time at which the call stops at the latest, in absolute reduced time units
        (``math.inf``: none).

    Returns
    -------
    int
        The collisions made.
    """
    m, inertia, alpha, vc, budget, collapse, vs, inv_temp, n_f, sd_f, mean_f, n_r, sd_r, mean_r, sd = \
        _constants(params)
    speed_unit = math.sqrt(params[contact.P_T] / M)
    h = params[contact.P_H]
    vx = state[contact.S_VX]
    vy = state[contact.S_VY]
    omega = state[contact.S_OMEGA]
    time = state[contact.S_TIME]
    s_et = acc[contact.A_ET]
    s_er = acc[contact.A_ER]
    s_et2 = acc[contact.A_ET2]
    s_er2 = acc[contact.A_ER2]
    s_time = acc[contact.A_TIME]
    done = 0
    cand = 0
    while done < max_collisions and time < max_time:
        wait, ux, uy, nc, returning = _next_arrival(vx, vy, n_f, sd_f, mean_f, n_r, sd_r, mean_r, rng)
        if not wait < _INF or not omega - omega == 0.0:
            counts[contact.C_ERROR] = contact.ERR_CANDIDATES if nc < 0 else contact.ERR_NONFINITE
            break
        cand += nc
        cut = time + wait > max_time
        if cut:
            wait = max_time - time
        # kept on purpose as a twin of dsmc.contact.run_chunk's accumulation of a flight:
        # one shared inline helper returning the five sums slowed the contact loop by 25 %
        e_t = 0.5 * M * (vx * vx + vy * vy) * inv_temp
        e_r = 0.5 * inertia * omega * omega * inv_temp
        s_et += e_t * wait
        s_er += e_r * wait
        s_et2 += e_t * e_t * wait
        s_er2 += e_r * e_r * wait
        s_time += wait
        _tally_wait(vx, vy, wait, m, sd, speed_unit, tally)
        fill = state[contact.S_BINFILL] + wait
        if fill < h:
            state[contact.S_BINFILL] = fill
            state[contact.S_BINT] += e_t * wait
            state[contact.S_BINR] += e_r * wait
        else:
            contact._add_flight(e_t, e_r, wait, state[contact.S_THETA0], vx, vy, omega, state, params,
                          counts, blocks, hist, hmom)
        if cut:
            time = max_time
            state[contact.S_THETA0] = np.fmod(state[contact.S_THETA0] + omega * wait, _TWO_PI)
            break
        time += wait
        before = tally[X_COLL]
        vx, vy, omega, contacts = _encounter_at_entry(vx, vy, omega, ux, uy, returning, m, inertia, alpha, vc,
                                                      budget, collapse, vs, tally, rng)
        state[contact.S_THETA0] = _TWO_PI * uniform(rng)
        done += int(tally[X_COLL] - before)
    acc[contact.A_ET] = s_et
    acc[contact.A_ER] = s_er
    acc[contact.A_ET2] = s_et2
    acc[contact.A_ER2] = s_er2
    acc[contact.A_TIME] = s_time
    state[contact.S_VX] = vx
    state[contact.S_VY] = vy
    state[contact.S_OMEGA] = omega
    state[contact.S_THETA] = state[contact.S_THETA0]
    state[contact.S_TIME] = time
    counts[contact.C_COLL] += done
    counts[contact.C_CAND] += cand
    return done


@jit()
def relax_replica(state, rng, params, times, sum_t, sum_t2, sum_r, sum_r2, tally):
    """As ``dsmc.contact.relax_replica`` with the encounter operator: add E_T/T, (E_T/T)^2,
    E_R/T, (E_R/T)^2 of one replica at the sorted ``times`` to the ensemble sums (the state
    at t is the one after every encounter before t).

    Parameters
    ----------
    state : numpy.ndarray
        The needle's state (``contact.S_*``, float64), updated in place.
    rng : numpy.ndarray
        The replica's generator state (uint64[4]), advanced in place.
    params : numpy.ndarray
        The parameters (``contact.P_*`` and ``P_*``, :func:`needlebath.dsmc.replica.kernel_params`).
    times : numpy.ndarray
        Sorted times, in absolute reduced time units.
    sum_t, sum_t2, sum_r, sum_r2 : numpy.ndarray
        The ensemble sums of E_T/T, (E_T/T)^2, E_R/T, (E_R/T)^2 at ``times``, added to in place.
    tally : numpy.ndarray
        The encounter tallies (``X_*``, :func:`new_tally`), added to in place.

    Returns
    -------
    tuple of (int, int)
        (collisions, candidates); collisions = -1 when a wait could not be drawn.
    """
    m, inertia, alpha, vc, budget, collapse, vs, inv_temp, n_f, sd_f, mean_f, n_r, sd_r, mean_r, sd = \
        _constants(params)
    vx = state[contact.S_VX]
    vy = state[contact.S_VY]
    omega = state[contact.S_OMEGA]
    t = 0.0
    j = 0
    nt = times.shape[0]
    ncoll = 0
    cand = 0
    while j < nt:
        wait, ux, uy, nc, returning = _next_arrival(vx, vy, n_f, sd_f, mean_f, n_r, sd_r, mean_r, rng)
        if not wait < _INF or not omega - omega == 0.0:
            return -1, cand
        cand += nc
        t += wait
        x_t = 0.5 * M * (vx * vx + vy * vy) * inv_temp
        x_r = 0.5 * inertia * omega * omega * inv_temp
        while j < nt and times[j] < t:
            sum_t[j] += x_t
            sum_t2[j] += x_t * x_t
            sum_r[j] += x_r
            sum_r2[j] += x_r * x_r
            j += 1
        before = tally[X_COLL]
        vx, vy, omega, contacts = _encounter_at_entry(vx, vy, omega, ux, uy, returning, m, inertia, alpha, vc,
                                                      budget, collapse, vs, tally, rng)
        ncoll += int(tally[X_COLL] - before)
    state[contact.S_VX] = vx
    state[contact.S_VY] = vy
    state[contact.S_OMEGA] = omega
    return ncoll, cand
