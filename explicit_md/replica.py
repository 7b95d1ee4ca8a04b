"""One MD replica: the needle, its bath points and the kernels' arrays, advanced by the
event loop in chunks."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from needlebath._rng import streams_of
from needlebath.scene import Scene

from . import _bath_implicit, _events, _layout
from ._heap import heap_build
from ._layout import DiskBath, Heap, Points, Samples, Streams
from .plan import (ALL_ACTIVE_BELOW, BATH_BINS, BOX_BINS, HIST_BINS, HIST_RANGE, NEEDLE_SPEED_CAP,
                   NEEDLE_SPEED_CAP_IMPLICIT, NEEDLE_SPEED_CAP_LARGE,
                   PROFILE_RANGE, R_ACTIVE, R_WAKE, REEMIT_KEEP, _check_far_bath, _check_returns,
                   _profile_range)

__all__ = ["Replica", "ReplicaRun", "RelaxRun"]


def compiled_entry(dispatcher, args):
    """The compiled entry point of a numba ``dispatcher`` for the types of ``args``, or None.

    numba's dispatch resolves the type of every argument at each call; for the named groups of
    arrays of the event loop that costs about 5 us a call (6.3 us against 1.4 us through the
    entry point, measured), over the ~2000 calls a replica makes 2-3 % of the MD's time at
    alpha = 0.9. The entry point runs the same compiled code, so the numbers are the same;
    it is only valid while the arguments keep their types (they do: the same arrays, or
    grown ones of the same dtype and layout, and the same scalar kinds).

    Parameters
    ----------
    dispatcher : numba dispatcher
        A compiled kernel (already called with ``args``).
    args : tuple
        The arguments of that call.

    Returns
    -------
    callable or None
        The entry point, or None when no compiled overload matches (then call the dispatcher).
    """
    try:
        sig = tuple(dispatcher.typeof_pyval(a) for a in args)
        cres = dispatcher.overloads.get(sig)
    except Exception:  # a dispatcher without these internals: dispatch as usual
        return None
    return None if cres is None else cres.entry_point


class Replica:
    """The state of one MD replica: the arrays of the numba kernels (``_layout``), advanced
    by the event loop ``_events.run`` in the far-bath mode chosen here.

    Parameters
    ----------
    scene : Scene
        Restitution alpha, mass ratio m/M, inertia I/(M L^2), density n L^2, temperature T.
    box : float
        Window side B in units of L.
    walls : {"thermal", "specular"}
        Thermal walls re-emit points with the flux-weighted Maxwellian at T; specular walls
        reflect them (explicit far bath only).
    seed : numpy.random.SeedSequence or numpy.ndarray
        The replica's own streams: generator states of shape (2, 4) (dynamics, bath-profile
        Monte Carlo; :func:`needlebath._rng.replica_streams`), or a SeedSequence to draw them
        from (:func:`needlebath._rng.streams_of`).
    collapse_speed : float
        Regularisation speed v_c (units of sqrt(T/M)).
    histograms, bath : bool
        Whether to sample the needle velocity histograms / the bath profiles.
    sample_dt : float
        Time between needle histogram samples, units of L sqrt(M/T).
    bath_dt : float, optional
        Time between bath profile samples (absolute time units); default: about 20 point
        evaluations per unit time (explicit), or every 4 time units at least (implicit).
    n_points : int, optional
        Slots for bath points; default: n B^2 (explicit), 64 or more (implicit; the slots
        double when they run short).
    r_active : float, optional
        Radius of the active zone around the needle centre, units of L (default
        :data:`explicit_md.plan.R_ACTIVE`; implicit below
        :data:`explicit_md.plan.ALL_ACTIVE_BELOW`: inf, every tracked point active).
    r_wake : float, optional
        Wake-up radius, units of L (default :data:`explicit_md.plan.R_WAKE`).
    cap : float, optional
        Needle speed cap of the wake-up times in units of the needle's measured rms speed
        per component (default from :mod:`explicit_md.plan`).
    far_bath : {"implicit", "explicit"}, optional
        Every point of the window simulated (``explicit``), or only those inside the
        needle's disk and those that have touched the needle (``implicit``, the
        needle-disk bath, ``_bath_implicit``). Default, as :func:`explicit_md.run`:
        :data:`explicit_md.plan.DEFAULT_FAR_BATH` with thermal walls, ``explicit`` with
        specular ones.
    returns : bool
        True (default): the MD, in which a point that touched the needle is followed until
        the window's wall and may come back. False (implicit far bath only): the
        overlap-only MD, every point forgotten when it leaves the needle's disk and every
        fresh entry accepted unchecked (``_bath_implicit``).
    """

    def __init__(self, scene: Scene, box: float, walls: str, seed, collapse_speed: float,
                 histograms: bool = False, bath: bool = True, sample_dt: float = 0.05,
                 bath_dt: float | None = None, n_points: int | None = None,
                 r_active: float = None, r_wake: float = None, cap: float = None,
                 far_bath: str | None = None, returns: bool = True):
        far_bath = _check_far_bath(far_bath, walls, box)
        self.returns = _check_returns(returns, far_bath)
        self.implicit = far_bath == "implicit"
        self.far_bath = far_bath
        if self.implicit:
            # slots: the points inside the needle's disk and the touched ones (the arrays
            # grow when they run short)
            n_points = 64 if n_points is None else n_points
            if r_active is None and scene.density < ALL_ACTIVE_BELOW:
                r_active = math.inf
        r_active = R_ACTIVE if r_active is None else r_active
        r_wake = R_WAKE if r_wake is None else r_wake
        if cap is None:
            npts0 = n_points if n_points is not None else scene.density * box * box
            cap = NEEDLE_SPEED_CAP if npts0 <= 1000 else NEEDLE_SPEED_CAP_LARGE
            cap = NEEDLE_SPEED_CAP_IMPLICIT if self.implicit else cap
        T = scene.temperature
        n = scene.density
        self.scene = scene
        self.box = box
        npts = n_points if n_points is not None else max(1, int(round(n * box * box)))
        self.n_points = npts
        fp = np.zeros(_layout.NFP)
        fp[_layout.P_HALFBOX] = 0.5 * box
        fp[_layout.P_HALF] = 0.5
        fp[_layout.P_M] = scene.mass_ratio
        fp[_layout.P_I] = scene.inertia
        fp[_layout.P_ALPHA] = scene.restitution
        fp[_layout.P_VC] = collapse_speed * math.sqrt(T)
        fp[_layout.P_T] = T
        fp[_layout.P_SIG] = math.sqrt(T / scene.mass_ratio)
        fp[_layout.P_RACT] = r_active
        fp[_layout.P_RWAKE] = r_wake
        fp[_layout.P_WCONF] = 0.25 * box
        # the wake-up test's square (_geometry.cone_wake): the confinement square widened by
        # R_wake
        fp[_layout.P_WSQ] = fp[_layout.P_WCONF] + r_wake
        fp[_layout.P_DENS] = n
        # Monte Carlo candidates per profile sample for the untracked bath outside R: half
        # the number of bath points in the profile disk (then their noise is comparable
        # with the bath's own Poisson noise)
        fp[_layout.P_NMC] = max(4, round(0.5 * n * math.pi * _profile_range(box, True) ** 2))
        fp[_layout.P_DTS] = sample_dt * math.sqrt(1.0 / T)
        # a bath-profile sample costs O(N): one every N/20 time units costs ~ 20 point
        # evaluations per unit time (~ 15 per needle collision at n L^2 = 1), whatever N.
        # Implicit: the tracked points plus P_NMC Monte Carlo candidates, one sample every
        # 4 time units at least (the bath within the profile range is renewed in ~2.5), and
        # in a dilute bath one every 1/n (about one per needle collision)
        if bath_dt is None:
            if self.implicit:
                bath_dt = max(4.0, 1.0 / n, n * math.pi * PROFILE_RANGE ** 2 / 5.0) / math.sqrt(T)
            else:
                bath_dt = max(0.5, npts / 20.0) / math.sqrt(T)
        fp[_layout.P_DTB] = bath_dt
        fp[_layout.P_EPS] = 1e-12
        fp[_layout.P_HVMAX] = HIST_RANGE * math.sqrt(T)
        fp[_layout.P_HWMAX] = HIST_RANGE * math.sqrt(T / scene.inertia)
        fp[_layout.P_RMAX] = _profile_range(box, self.implicit)
        fp[_layout.P_REBASE] = 256.0
        fp[_layout.P_CAP0] = cap
        # no wake-ups when every point is active
        fp[_layout.P_SLACK] = r_wake - 0.5 - 0.05 if math.isfinite(r_active) else math.inf
        ip = np.zeros(_layout.NIP, dtype=np.int64)
        ip[_layout.I_WALLS] = 0 if walls == "thermal" else 1
        ip[_layout.I_HIST] = 1 if histograms else 0
        ip[_layout.I_NBIN] = HIST_BINS
        ip[_layout.I_NRB] = BATH_BINS
        ip[_layout.I_BATH] = 1 if bath else 0
        ip[_layout.I_NX] = BOX_BINS
        ip[_layout.I_RETURNS] = 1 if self.returns else 0
        self.fp, self.ip = fp, ip
        self.fs = np.zeros(_layout.NFS)
        self.acc = np.zeros(_layout.NACC)
        self.cnt = np.zeros(_layout.NCNT, dtype=np.int64)
        # the dynamics' stream, and a second one for the Monte Carlo part of the implicit
        # bath profile (so the dynamics does not depend on whether the profile is sampled)
        streams = seed if isinstance(seed, np.ndarray) else streams_of(seed, 2)
        self.streams = Streams(streams[0].copy(), streams[1].copy())
        self.samples = Samples(hist=np.zeros((3, HIST_BINS)), hmom=np.zeros((3, 2)),
                               radial=np.zeros((BATH_BINS, 2)), slabs=np.zeros((BOX_BINS, 2)),
                               area=np.zeros(BATH_BINS), reemitted=np.zeros((REEMIT_KEEP, 2)))
        # the far-bath flags of the kernels (explicit, implicit): 1 for the mode that runs,
        # None for the other (a compile-time choice, see _events); the slot lists and the
        # rings are the implicit mode's (no rows in the explicit one)
        self._modes = (None, 1) if self.implicit else (1, None)
        self._run_entry = None  # the event loop's compiled entry point, once resolved
        if self.implicit:
            # free slots kept before an event (a fresh entry adds one point); the start fills
            # the needle's disk with a Poisson number of mean n pi/4 (+ 8 standard deviations)
            ip[_layout.I_MARGIN] = 4
            mean = n * math.pi / 4
            self.n_points = npts = max(npts, int(mean + 8 * math.sqrt(mean) + 16))
            self.disk = DiskBath(np.zeros((npts, _layout.NFREEL), dtype=np.int64),
                                 np.zeros((_layout.EPOCHS, _layout.NEP)),
                                 np.zeros((_layout.FLIGHTS, _layout.NFL)))
        else:
            self.disk = DiskBath(np.zeros((0, _layout.NFREEL), dtype=np.int64),
                                 np.zeros((0, _layout.NEP)), np.zeros((0, _layout.NFL)))
        self._alloc(npts)
        _events.init(self.fs, fp, self.acc, self.cnt, self.point_tables, self.heap, self.disk,
                     self.streams.dynamics, *self._modes)

    def _alloc(self, npts):
        self.point_tables = Points(np.zeros((npts, _layout.NPF)), np.zeros((npts, _layout.NPI), dtype=np.int64),
                             np.zeros(npts, dtype=np.int64), np.full(npts, -1, dtype=np.int64))
        self.heap = Heap(np.full(npts, np.inf), np.arange(npts, dtype=np.int64),
                         np.arange(npts, dtype=np.int64))

    def _grow_flights(self):
        """Double the ring of flights of an implicit replica, each flight it holds moved to
        its row in the larger ring (flight j in row j % F). At MAX_FLIGHTS the ring stays
        and the horizon is cut to half the time it covers: a check that needs more is then
        counted in A_LOOKBACK."""
        old = self.disk.flights
        cap = old.shape[0]
        cnt = self.cnt
        if cap >= _layout.MAX_FLIGHTS:
            nf = int(cnt[_layout.C_NFLIGHT])
            self.fs[_layout.S_HORIZON] = 0.5 * (self.time - old[(nf - cap + 1) % cap, _layout.FL_T0])
            return
        j = np.arange(cnt[_layout.C_FLOLD], cnt[_layout.C_NFLIGHT])
        flights = np.zeros((2 * cap, _layout.NFL))
        flights[j % (2 * cap)] = old[j % cap]
        self.disk = self.disk._replace(flights=flights)

    def _grow(self):
        """Double the slots of an implicit replica (keeps every point and its event)."""
        old_points, old_heap, old_slots = self.point_tables, self.heap, self.disk.slots
        old = old_points.floats.shape[0]
        new = 2 * old
        keys = np.full(new, np.inf)
        keys[:old] = old_heap.key[old_heap.position]
        self._alloc(new)
        for a, b in zip(self.point_tables, old_points):
            a[:old] = b
        heap_build(*self.heap, keys)
        nf = self.cnt[_layout.C_NFREE]
        freel = np.zeros((new, _layout.NFREEL), dtype=np.int64)
        freel[:nf, _layout.F_FREE] = old_slots[:nf, _layout.F_FREE]
        freel[nf:nf + new - old, _layout.F_FREE] = np.arange(new - 1, old - 1, -1)
        freel[:old, _layout.F_LIVE] = old_slots[:, _layout.F_LIVE]
        freel[:old, _layout.F_LPOS] = old_slots[:, _layout.F_LPOS]
        freel[old:, _layout.F_LPOS] = -1
        self.disk = self.disk._replace(slots=freel)
        self.cnt[_layout.C_NFREE] = nf + new - old
        self.n_points = new

    @property
    def tracked(self) -> int:
        """Points currently simulated (all of them in the explicit mode)."""
        if not self.implicit:
            return self.point_tables.floats.shape[0]
        return int(self.cnt[_layout.C_NLIVE])

    @property
    def time(self) -> float:
        """Absolute time of the run (units of L sqrt(M/T))."""
        return self.fs[_layout.S_T] + self.fs[_layout.S_ORIGIN]

    def advance(self, collisions: int, *, t_stop: float = np.inf, max_events: int | None = None) -> int:
        """Run until ``collisions`` more needle collisions (or absolute time ``t_stop``).

        Parameters
        ----------
        collisions : int
            Needle collisions to run (hops not counted).
        t_stop : float
            Absolute time of the run at which to stop, units of L sqrt(M/T) at T = 1.
        max_events : int, optional
            Point events allowed (default 10^4 per collision plus 10^7 plus 10^3 per slot).

        Returns
        -------
        int
            0 if the collisions were reached, 1 if ``t_stop`` was.

        Raises
        ------
        RuntimeError
            The event budget is exhausted: a stalled run is an error, never an endless loop.
        """
        if max_events is None:
            max_events = int(min(10_000 * collisions + 10_000_000 + 1000 * self.n_points, 2**62))
        start = self.acc[_layout.A_COLL]
        ev0 = self.acc[_layout.A_EVENTS]
        while True:
            left = collisions - (self.acc[_layout.A_COLL] - start)
            budget = max_events - int(self.acc[_layout.A_EVENTS] - ev0)
            args = (self.fs, self.fp, self.ip, self.acc, self.cnt, self.point_tables, self.heap, self.disk,
                    self.samples, self.streams, float(left), float(t_stop), int(max(budget, 0)), *self._modes)
            if self._run_entry is None:
                status = _events.run(*args)
                self._run_entry = compiled_entry(_events.run, args)
            else:
                status = self._run_entry(*args)
            if status == -2:  # the implicit mode needs more slots
                self._grow()
            elif status == -3:  # or a longer ring of flights
                self._grow_flights()
            else:
                break
        if status < 0:
            raise RuntimeError(
                f"MD event budget exceeded: {max_events} events without reaching {collisions} "
                f"needle collisions (a stall, e.g. an unresolved inelastic collapse; "
                f"try a larger collapse_speed)")
        return status

    def set_needle(self, vx: float, vy: float, omega: float) -> None:
        """Give the needle a new velocity and angular velocity now (re-plans every point).

        Parameters
        ----------
        vx, vy : float
            Velocity of the needle centre, units of L per time unit (sqrt(T/M) at M = 1).
        omega : float
            Angular velocity, rad per time unit.
        """
        while self.implicit and _bath_implicit.ring_short(self.fs, self.cnt, self.disk.flights):
            self._grow_flights()
        _events.set_needle(float(vx), float(vy), float(omega), self.fs, self.fp, self.acc, self.cnt,
                           self.point_tables, self.heap, self.disk, self.streams.dynamics, *self._modes)

    def reset_statistics(self) -> None:
        """Forget all averages (end of burn-in); the dynamical state is kept (each point's
        count of entries before its last entry, PENT, moves with the entry counter, so a
        passage under way still sees the entries after its own)."""
        self.point_tables.floats[:, _layout.PENT] -= self.acc[_layout.A_ENTER]
        self.acc[:] = 0.0
        for a in (self.samples.hist, self.samples.hmom, self.samples.radial, self.samples.slabs,
                  self.samples.area):
            a[:] = 0.0

    # --- snapshots (tests) ---------------------------------------------------------------
    def needle_state(self, t: float | None = None) -> dict:
        """Needle centre, velocity, angle and angular velocity at absolute time t.

        Parameters
        ----------
        t : float, optional
            Absolute time of the run, no earlier than the needle's last velocity change
            (default now).

        Returns
        -------
        dict
            ``x``, ``y`` (window coordinates, L), ``vx``, ``vy`` (L per time unit),
            ``theta`` (rad), ``omega`` (rad per time unit).
        """
        fs = self.fs
        tr = (self.time if t is None else t) - fs[_layout.S_ORIGIN]
        dt = tr - fs[_layout.S_TN]
        return {"x": fs[_layout.S_X] + fs[_layout.S_VX] * dt, "y": fs[_layout.S_Y] + fs[_layout.S_VY] * dt,
                "vx": fs[_layout.S_VX], "vy": fs[_layout.S_VY], "theta": fs[_layout.S_TH] + fs[_layout.S_OM] * dt,
                "omega": fs[_layout.S_OM]}

    def points(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities of the simulated points at absolute time t.

        Parameters
        ----------
        t : float, optional
            Absolute time of the run (default now).

        Returns
        -------
        positions : numpy.ndarray
            Shape (N, 2), window coordinates (L); N every point (explicit) or the tracked
            points (implicit).
        velocities : numpy.ndarray
            Shape (N, 2), L per time unit.
        """
        tr = (self.time if t is None else t) - self.fs[_layout.S_ORIGIN]
        fpt, ipt = self.point_tables.floats, self.point_tables.ints
        fpt = fpt[ipt[:, _layout.KIND] != _layout.FREE] if self.implicit else fpt
        dt = tr - fpt[:, _layout.PT]
        pos = fpt[:, [_layout.PX, _layout.PY]] + fpt[:, [_layout.PVX, _layout.PVY]] * dt[:, None]
        return pos, fpt[:, [_layout.PVX, _layout.PVY]].copy()

    def total_energy(self) -> float:
        """Kinetic energy of the needle and of the simulated points.

        Returns
        -------
        float
            M abs(V)^2/2 + I omega^2/2 + sum m abs(u)^2/2 over every slot, units of M L^2
            per time unit squared.
        """
        fs = self.fs
        m = self.scene.mass_ratio
        fpt = self.point_tables.floats
        return (0.5 * (fs[_layout.S_VX] ** 2 + fs[_layout.S_VY] ** 2) + 0.5 * self.scene.inertia * fs[_layout.S_OM] ** 2
                + 0.5 * m * float(np.sum(fpt[:, _layout.PVX] ** 2 + fpt[:, _layout.PVY] ** 2)))

    def total_momentum(self) -> np.ndarray:
        """Momentum of the needle and of the simulated points.

        Returns
        -------
        numpy.ndarray
            M V + sum m u over every slot, shape (2,), units of M L per time unit.
        """
        fs = self.fs
        m = self.scene.mass_ratio
        fpt = self.point_tables.floats
        return np.array([fs[_layout.S_VX] + m * fpt[:, _layout.PVX].sum(), fs[_layout.S_VY] + m * fpt[:, _layout.PVY].sum()])



class ReplicaRun(NamedTuple):
    """What one replica of :func:`explicit_md.run` returns."""

    replica: Replica
    """The replica after its run: its accumulators (``acc``, burn-in excluded), samples and state."""
    stretches: np.ndarray
    """The accumulator columns ``solver._SERIES_COLS`` after each production stretch, shape
    (stretches, columns): the series of the blocking errors."""
    burn_in_collisions: float
    """Collisions of the burn-in."""
    burn_in_time: float
    """Simulated time of the burn-in (absolute units, L sqrt(M/T) at T = 1)."""
    cpu_seconds: float
    """CPU seconds of the replica's thread."""


class RelaxRun(NamedTuple):
    """What one replica of :func:`explicit_md.relax` returns."""

    energies: np.ndarray
    """M v^2 / (2T) and I omega^2 / T of the needle at the requested times, shape (2, times)."""
    collisions: float
    """Needle collisions (hops not counted)."""
    hops: float
    """Hops of sustained contacts."""
    events: float
    """Point events of the event loop."""
