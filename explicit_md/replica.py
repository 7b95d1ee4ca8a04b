"""One MD replica: the needle, its bath points and the kernels' arrays, advanced by the
event loop in chunks."""

from __future__ import annotations

import math

import numpy as np

from needlebath._rng import streams_of
from needlebath.scene import Scene

from . import _bath_implicit as IB
from . import _events as EV
from . import _layout as L
from ._heap import heap_build
from .plan import (ALL_ACTIVE_BELOW, BATH_BINS, BOX_BINS, HIST_BINS, HIST_RANGE, NEEDLE_SPEED_CAP,
                   NEEDLE_SPEED_CAP_IMPLICIT, NEEDLE_SPEED_CAP_LARGE,
                   PROFILE_RANGE, R_ACTIVE, R_WAKE, REEMIT_KEEP, _check_far_bath, _check_returns,
                   _profile_range)

__all__ = ["Replica"]


class Replica:
    """The state of one MD replica: the arrays of the numba kernels (``_layout``), advanced
    by the event loop ``_events.run`` in the far-bath mode chosen here.

    Parameters
    ----------
    scene : Scene
    box : float
        Window side in units of L.
    walls : {"thermal", "specular"}
    seed : numpy.random.SeedSequence or numpy.ndarray
        The replica's own streams: generator states of shape (2, 4) (dynamics, bath-profile
        Monte Carlo; :func:`needlebath._rng.replica_streams`), or a SeedSequence to draw them
        from (:func:`needlebath._rng.streams_of`).
    collapse_speed : float
        Regularisation speed v_c (units of sqrt(T/M)).
    histograms, bath : bool
        Whether to sample the needle velocity histograms / the bath profiles.
    far_bath : {"explicit", "implicit"}
        Every point of the window simulated, or only those inside the needle's disk and
        those that have touched the needle (the needle-disk bath, ``_bath_implicit``;
        default here ``explicit``, the low-level tests' reference).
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
                 far_bath: str = "explicit", returns: bool = True):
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
        fp = np.zeros(L.NFP)
        fp[L.P_HALFBOX] = 0.5 * box
        fp[L.P_HALF] = 0.5
        fp[L.P_M] = scene.mass_ratio
        fp[L.P_I] = scene.inertia
        fp[L.P_ALPHA] = scene.restitution
        fp[L.P_VC] = collapse_speed * math.sqrt(T)
        fp[L.P_T] = T
        fp[L.P_SIG] = math.sqrt(T / scene.mass_ratio)
        fp[L.P_RACT] = r_active
        fp[L.P_RWAKE] = r_wake
        fp[L.P_WCONF] = 0.25 * box
        # the wake-up test's square (_geometry.cone_wake): the confinement square widened by
        # R_wake
        fp[L.P_WSQ] = fp[L.P_WCONF] + r_wake
        fp[L.P_DENS] = n
        # Monte Carlo candidates per profile sample for the untracked bath outside R: half
        # the number of bath points in the profile disk (then their noise is comparable
        # with the bath's own Poisson noise)
        fp[L.P_NMC] = max(4, round(0.5 * n * math.pi * _profile_range(box, True) ** 2))
        fp[L.P_DTS] = sample_dt * math.sqrt(1.0 / T)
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
        fp[L.P_DTB] = bath_dt
        fp[L.P_EPS] = 1e-12
        fp[L.P_HVMAX] = HIST_RANGE * math.sqrt(T)
        fp[L.P_HWMAX] = HIST_RANGE * math.sqrt(T / scene.inertia)
        fp[L.P_RMAX] = _profile_range(box, self.implicit)
        fp[L.P_REBASE] = 256.0
        fp[L.P_CAP0] = cap
        # no wake-ups when every point is active
        fp[L.P_SLACK] = r_wake - 0.5 - 0.05 if math.isfinite(r_active) else math.inf
        ip = np.zeros(L.NIP, dtype=np.int64)
        ip[L.I_WALLS] = 0 if walls == "thermal" else 1
        ip[L.I_HIST] = 1 if histograms else 0
        ip[L.I_NBIN] = HIST_BINS
        ip[L.I_NRB] = BATH_BINS
        ip[L.I_BATH] = 1 if bath else 0
        ip[L.I_NX] = BOX_BINS
        ip[L.I_RETURNS] = 1 if self.returns else 0
        self.fp, self.ip = fp, ip
        self.fs = np.zeros(L.NFS)
        self.acc = np.zeros(L.NACC)
        self._alloc(npts)
        self.cnt = np.zeros(L.NCNT, dtype=np.int64)
        # the dynamics' stream, and a second one for the Monte Carlo part of the implicit
        # bath profile (so the dynamics does not depend on whether the profile is sampled)
        streams = seed if isinstance(seed, np.ndarray) else streams_of(seed, 2)
        self.rng, self.rng_mc = streams[0].copy(), streams[1].copy()
        self.hist = np.zeros((3, HIST_BINS))
        self.hmom = np.zeros((3, 2))
        self.bathr = np.zeros((BATH_BINS, 2))
        self.bathx = np.zeros((BOX_BINS, 2))
        self.reem = np.zeros((REEMIT_KEEP, 2))
        self.barea = np.zeros(BATH_BINS)
        # the far-bath flags of the kernels (explicit, implicit): 1 for the mode that runs,
        # None for the other (a compile-time choice, see _events); the slot lists and the
        # epoch ring are the implicit mode's (empty in the explicit one)
        self._modes = (None, 1) if self.implicit else (1, None)
        self.freel = np.zeros((0, L.NFREEL), dtype=np.int64)
        self.epochs = np.zeros((0, L.NEP))
        self.flights = np.zeros((0, L.NFL))
        if self.implicit:
            # free slots kept before an event (a fresh entry adds one point); the start fills
            # the needle's disk with a Poisson number of mean n pi/4 (+ 8 standard deviations)
            ip[L.I_MARGIN] = 4
            mean = n * math.pi / 4
            self.n_points = npts = max(npts, int(mean + 8 * math.sqrt(mean) + 16))
            self._alloc(npts)
            self.freel = np.zeros((npts, L.NFREEL), dtype=np.int64)
            self.epochs = np.zeros((L.EPOCHS, L.NEP))
            self.flights = np.zeros((L.FLIGHTS, L.NFL))
        EV.init(self.fs, fp, self.acc, self.fpt, self.ipt, self.hkey, self.hid, self.hpos,
                self.alist, self.apos, self.cnt, self.freel, self.epochs, self.flights, self.rng,
                *self._modes)

    def _alloc(self, npts):
        self.fpt = np.zeros((npts, L.NPF))
        self.ipt = np.zeros((npts, L.NPI), dtype=np.int64)
        self.hkey = np.full(npts, np.inf)
        self.hid = np.arange(npts, dtype=np.int64)
        self.hpos = np.arange(npts, dtype=np.int64)
        self.alist = np.zeros(npts, dtype=np.int64)
        self.apos = np.full(npts, -1, dtype=np.int64)

    def _grow_flights(self):
        """Double the ring of flights of an implicit replica, each flight it holds moved to
        its row in the larger ring (flight j in row j % F). At MAX_FLIGHTS the ring stays
        and the horizon is cut to half the time it covers: a check that needs more is then
        counted in A_LOOKBACK."""
        cap = self.flights.shape[0]
        cnt = self.cnt
        if cap >= L.MAX_FLIGHTS:
            nf = int(cnt[L.C_NFLIGHT])
            self.fs[L.S_HORIZON] = 0.5 * (self.time - self.flights[(nf - cap + 1) % cap, L.FL_T0])
            return
        j = np.arange(cnt[L.C_FLOLD], cnt[L.C_NFLIGHT])
        flights = np.zeros((2 * cap, L.NFL))
        flights[j % (2 * cap)] = self.flights[j % cap]
        self.flights = flights

    def _grow(self):
        """Double the slots of an implicit replica (keeps every point and its event)."""
        old = self.fpt.shape[0]
        new = 2 * old
        keys = np.full(new, np.inf)
        keys[:old] = self.hkey[self.hpos]
        fpt, ipt, alist, apos = self.fpt, self.ipt, self.alist, self.apos
        self._alloc(new)
        self.fpt[:old] = fpt
        self.ipt[:old] = ipt
        self.alist[:old] = alist
        self.apos[:old] = apos
        heap_build(self.hkey, self.hid, self.hpos, keys)
        nf = self.cnt[L.C_NFREE]
        freel = np.zeros((new, L.NFREEL), dtype=np.int64)
        freel[:nf, L.F_FREE] = self.freel[:nf, L.F_FREE]
        freel[nf:nf + new - old, L.F_FREE] = np.arange(new - 1, old - 1, -1)
        freel[:old, L.F_LIVE] = self.freel[:, L.F_LIVE]
        freel[:old, L.F_LPOS] = self.freel[:, L.F_LPOS]
        freel[old:, L.F_LPOS] = -1
        self.freel = freel
        self.cnt[L.C_NFREE] = nf + new - old
        self.n_points = new

    @property
    def tracked(self) -> int:
        """Points currently simulated (all of them in the explicit mode)."""
        if not self.implicit:
            return self.fpt.shape[0]
        return int(self.cnt[L.C_NLIVE])

    @property
    def time(self) -> float:
        """Absolute time of the run (units of L sqrt(M/T))."""
        return self.fs[L.S_T] + self.fs[L.S_ORIGIN]

    def advance(self, collisions: int, *, t_stop: float = np.inf, max_events: int | None = None) -> int:
        """Run until ``collisions`` more needle collisions (or absolute time ``t_stop``).

        Raises RuntimeError if the event budget (default 10^4 events per collision plus
        10^7) is exhausted: a stalled run is an error, never an endless loop.
        """
        if max_events is None:
            max_events = int(min(10_000 * collisions + 10_000_000 + 1000 * self.n_points, 2**62))
        start = self.acc[L.A_COLL]
        ev0 = self.acc[L.A_EVENTS]
        while True:
            left = collisions - (self.acc[L.A_COLL] - start)
            budget = max_events - int(self.acc[L.A_EVENTS] - ev0)
            status = EV.run(self.fs, self.fp, self.ip, self.acc, self.fpt, self.ipt, self.hkey,
                            self.hid, self.hpos, self.alist, self.apos, self.cnt, self.freel,
                            self.epochs, self.flights, self.rng, self.rng_mc, self.hist, self.hmom, self.bathr,
                            self.bathx, self.barea, self.reem, float(left), float(t_stop),
                            int(max(budget, 0)), *self._modes)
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
        """Give the needle a new velocity and angular velocity now (re-plans every point)."""
        while self.implicit and IB.ring_short(self.fs, self.cnt, self.flights):
            self._grow_flights()
        EV.set_needle(float(vx), float(vy), float(omega), self.fs, self.fp, self.acc, self.fpt, self.ipt,
                      self.hkey, self.hid, self.hpos, self.cnt, self.freel, self.flights, self.rng,
                      *self._modes)

    def reset_statistics(self) -> None:
        """Forget all averages (end of burn-in); the dynamical state is kept (each point's
        count of entries before its last entry, PENT, moves with the entry counter, so a
        passage under way still sees the entries after its own)."""
        self.fpt[:, L.PENT] -= self.acc[L.A_ENTER]
        self.acc[:] = 0.0
        self.hist[:] = 0.0
        self.hmom[:] = 0.0
        self.bathr[:] = 0.0
        self.bathx[:] = 0.0
        self.barea[:] = 0.0

    # --- snapshots (tests) ---------------------------------------------------------------
    def needle_state(self, t: float | None = None) -> dict:
        """Needle centre, velocity, angle and angular velocity at absolute time t (default now)."""
        fs = self.fs
        tr = (self.time if t is None else t) - fs[L.S_ORIGIN]
        dt = tr - fs[L.S_TN]
        return {"x": fs[L.S_X] + fs[L.S_VX] * dt, "y": fs[L.S_Y] + fs[L.S_VY] * dt,
                "vx": fs[L.S_VX], "vy": fs[L.S_VY], "theta": fs[L.S_TH] + fs[L.S_OM] * dt,
                "omega": fs[L.S_OM]}

    def points(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) and velocities (N, 2) of the simulated points at absolute time t
        (default now; the implicit mode: the tracked points)."""
        tr = (self.time if t is None else t) - self.fs[L.S_ORIGIN]
        fpt = self.fpt[self.ipt[:, L.KIND] != L.FREE] if self.implicit else self.fpt
        dt = tr - fpt[:, L.PT]
        pos = fpt[:, [L.PX, L.PY]] + fpt[:, [L.PVX, L.PVY]] * dt[:, None]
        return pos, fpt[:, [L.PVX, L.PVY]].copy()

    def total_energy(self) -> float:
        fs = self.fs
        m = self.scene.mass_ratio
        return (0.5 * (fs[L.S_VX] ** 2 + fs[L.S_VY] ** 2) + 0.5 * self.scene.inertia * fs[L.S_OM] ** 2
                + 0.5 * m * float(np.sum(self.fpt[:, L.PVX] ** 2 + self.fpt[:, L.PVY] ** 2)))

    def total_momentum(self) -> np.ndarray:
        fs = self.fs
        m = self.scene.mass_ratio
        return np.array([fs[L.S_VX] + m * self.fpt[:, L.PVX].sum(), fs[L.S_VY] + m * self.fpt[:, L.PVY].sum()])

