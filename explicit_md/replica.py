"""One MD replica: the needle, its bath points and the kernels' arrays, advanced by the
event loop in chunks."""

from __future__ import annotations

import math

import numpy as np

from needlebath.scene import Scene

from . import _implicit as KI
from . import _kernel as K
from .plan import (BATH_BINS, BOX_BINS, HIST_BINS, HIST_RANGE, NEEDLE_SPEED_CAP, NEEDLE_SPEED_CAP_LARGE,
                   PROFILE_RANGE, R_ACTIVE, R_INNER, R_WAKE, REEMIT_KEEP, _check_far_bath, _implicit_geometry,
                   _profile_range)

__all__ = ["Replica"]


class Replica:
    """The state of one MD replica (arrays shared with the numba kernel).

    Parameters
    ----------
    scene : Scene
    box : float
        Window side in units of L.
    walls : {"thermal", "specular"}
    seed : numpy.random.SeedSequence
        The replica's own stream.
    collapse_speed : float
        Regularisation speed v_c (units of sqrt(T/M)).
    histograms, bath : bool
        Whether to sample the needle velocity histograms / the bath profiles.
    far_bath : {"explicit", "implicit"}
        Every point of the window simulated, or only those near the needle (see
        :func:`run`; default here ``explicit``, the low-level tests' reference).
    """

    def __init__(self, scene: Scene, box: float, walls: str, seed, collapse_speed: float,
                 histograms: bool = False, bath: bool = True, sample_dt: float = 0.05,
                 bath_dt: float | None = None, n_points: int | None = None,
                 r_active: float = None, r_wake: float = None, cap: float = None,
                 far_bath: str = "explicit"):
        far_bath = _check_far_bath(far_bath, walls, box)
        self.implicit = far_bath == "implicit"
        self.far_bath = far_bath
        if self.implicit:
            w_conf, r_in = _implicit_geometry(scene.density, box)
            n_points = max(64, int(4 * scene.density * math.pi * r_in ** 2 + 64))
            if r_active is None:  # every point in R active
                r_active = max(R_ACTIVE, r_in + w_conf + 0.08)
        r_active = R_ACTIVE if r_active is None else r_active
        r_wake = R_WAKE if r_wake is None else r_wake
        if cap is None:
            npts0 = n_points if n_points is not None else scene.density * box * box
            cap = NEEDLE_SPEED_CAP if npts0 <= 1000 else NEEDLE_SPEED_CAP_LARGE
        T = scene.temperature
        n = scene.density
        self.scene = scene
        self.box = box
        npts = n_points if n_points is not None else max(1, int(round(n * box * box)))
        self.n_points = npts
        fp = np.zeros(KI.NFP_IMP)
        fp[K.P_HALFBOX] = 0.5 * box
        fp[K.P_HALF] = 0.5
        fp[K.P_M] = scene.mass_ratio
        fp[K.P_I] = scene.inertia
        fp[K.P_ALPHA] = scene.restitution
        fp[K.P_VC] = collapse_speed * math.sqrt(T)
        fp[K.P_T] = T
        fp[K.P_RACT] = r_active
        fp[K.P_RWAKE] = r_wake
        fp[K.P_WCONF] = w_conf if self.implicit else 0.25 * box
        # the wake-up test's square (K.cone_wake): the confinement square widened by R_wake.
        # The implicit mode does without it (no use inside R, and then a re-centring leaves
        # every wake-up time valid: _implicit.recentre_imp re-plans only what R changes)
        fp[K.P_WSQ] = math.inf if self.implicit else fp[K.P_WCONF] + r_wake
        fp[KI.P_RIN] = r_in if self.implicit else R_INNER
        fp[KI.P_DENS] = n
        # Monte Carlo candidates per profile sample for the untracked bath outside R: half
        # the number of bath points in the profile disk (then their noise is comparable
        # with the bath's own Poisson noise)
        fp[KI.P_NMC] = max(4, round(0.5 * n * math.pi * _profile_range(box, True) ** 2))
        fp[K.P_DTS] = sample_dt * math.sqrt(1.0 / T)
        # a bath-profile sample costs O(N): one every N/20 time units costs ~ 20 point
        # evaluations per unit time (~ 15 per needle collision at n L^2 = 1), whatever N.
        # Implicit: the tracked points plus P_NMC Monte Carlo candidates, one sample every
        # 4 time units at least (the bath within the profile range is renewed in ~2.5)
        if bath_dt is None:
            if self.implicit:
                bath_dt = max(4.0, n * math.pi * PROFILE_RANGE ** 2 / 5.0) / math.sqrt(T)
            else:
                bath_dt = max(0.5, npts / 20.0) / math.sqrt(T)
        fp[K.P_DTB] = bath_dt
        fp[K.P_EPS] = 1e-12
        fp[K.P_HVMAX] = HIST_RANGE * math.sqrt(T)
        fp[K.P_HWMAX] = HIST_RANGE * math.sqrt(T / scene.inertia)
        fp[K.P_RMAX] = _profile_range(box, self.implicit)
        fp[K.P_REBASE] = 256.0
        fp[K.P_CAP0] = cap
        fp[K.P_SLACK] = r_wake - 0.5 - 0.05
        if self.implicit and r_in + w_conf < r_active:
            # every point in R is within R_act of the needle, hence active (contact and
            # disk-entry times are exact): no wake-up times, nothing for a re-plan to fix
            fp[K.P_SLACK] = math.inf
        ip = np.zeros(K.NIP, dtype=np.int64)
        ip[K.I_WALLS] = 0 if walls == "thermal" else 1
        ip[K.I_HIST] = 1 if histograms else 0
        ip[K.I_NBIN] = HIST_BINS
        ip[K.I_NRB] = BATH_BINS
        ip[K.I_REEMK] = REEMIT_KEEP
        ip[K.I_BATH] = 1 if bath else 0
        ip[K.I_NX] = BOX_BINS
        self.fp, self.ip = fp, ip
        self.fs = np.zeros(K.NFS)
        self.acc = np.zeros(K.NACC)
        self._alloc(npts)
        self.nact = np.zeros(1, dtype=np.int64)
        # the dynamics' stream, and a second one for the Monte Carlo part of the implicit
        # bath profile (so the dynamics does not depend on whether the profile is sampled)
        state = seed.generate_state(8, dtype=np.uint64)
        self.rng, self.rng_mc = state[:4].copy(), state[4:].copy()
        for s in (self.rng, self.rng_mc):
            if not s.any():  # xoshiro's one forbidden state
                s[0] = 1
        self.hist = np.zeros((3, HIST_BINS))
        self.hmom = np.zeros((3, 2))
        self.bathr = np.zeros((BATH_BINS, 2))
        self.bathx = np.zeros((BOX_BINS, 2))
        self.reem = np.zeros((REEMIT_KEEP, 2))
        if self.implicit:
            # free slots kept before an event: a re-centring's fill adds at most a Poisson
            # number of mean n pi R_in^2 (+ 8 standard deviations)
            mean = n * math.pi * r_in ** 2
            ip[KI.I_MARGIN] = int(mean + 8 * math.sqrt(mean) + 8)
            self.n_points = npts = max(npts, 2 * ip[KI.I_MARGIN])
            self._alloc(npts)
            self.cnt = np.zeros(4, dtype=np.int64)
            self.freel = np.zeros((npts, 3), dtype=np.int64)  # free stack, live list, positions
            self.epochs = np.zeros((KI.EPOCHS, KI.EP_COLS))
            self.barea = np.zeros(BATH_BINS)
            KI.init_implicit(self.fs, fp, ip, self.acc, self.fpt, self.ipt, self.hkey, self.hid,
                             self.hpos, self.alist, self.apos, self.cnt, self.freel, self.epochs,
                             self.rng)
            return
        K.init_state(self.fs, fp, ip, self.fpt, self.ipt, self.hkey, self.hid, self.hpos,
                     self.alist, self.apos, self.nact, self.rng)

    def _alloc(self, npts):
        self.fpt = np.zeros((npts, K.NPF))
        self.ipt = np.zeros((npts, K.NPI), dtype=np.int64)
        self.hkey = np.full(npts, np.inf)
        self.hid = np.arange(npts, dtype=np.int64)
        self.hpos = np.arange(npts, dtype=np.int64)
        self.alist = np.zeros(npts, dtype=np.int64)
        self.apos = np.full(npts, -1, dtype=np.int64)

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
        K.heap_build(self.hkey, self.hid, self.hpos, keys)
        nf = self.cnt[KI.C_NFREE]
        freel = np.zeros((new, 3), dtype=np.int64)
        freel[:nf, KI.F_FREE] = self.freel[:nf, KI.F_FREE]
        freel[nf:nf + new - old, KI.F_FREE] = np.arange(new - 1, old - 1, -1)
        freel[:old, KI.F_LIVE] = self.freel[:, KI.F_LIVE]
        freel[:old, KI.F_LPOS] = self.freel[:, KI.F_LPOS]
        freel[old:, KI.F_LPOS] = -1
        self.freel = freel
        self.cnt[KI.C_NFREE] = nf + new - old
        self.n_points = new

    @property
    def tracked(self) -> int:
        """Points currently simulated (all of them in the explicit mode)."""
        if not self.implicit:
            return self.fpt.shape[0]
        return int(self.cnt[KI.C_NLIVE])

    @property
    def time(self) -> float:
        """Absolute time of the run (units of L sqrt(M/T))."""
        return self.fs[K.S_T] + self.fs[K.S_ORIGIN]

    def advance(self, collisions: int, *, t_stop: float = np.inf, max_events: int | None = None) -> int:
        """Run until ``collisions`` more needle collisions (or absolute time ``t_stop``).

        Raises RuntimeError if the event budget (default 10^4 events per collision plus
        10^7) is exhausted: a stalled run is an error, never an endless loop.
        """
        if max_events is None:
            max_events = int(min(10_000 * collisions + 10_000_000 + 1000 * self.n_points, 2**62))
        if self.implicit:
            start = self.acc[K.A_COLL]
            ev0 = self.acc[K.A_EVENTS]
            while True:
                left = collisions - (self.acc[K.A_COLL] - start)
                budget = max_events - int(self.acc[K.A_EVENTS] - ev0)
                status = KI.run_implicit(self.fs, self.fp, self.ip, self.acc, self.fpt, self.ipt,
                                         self.hkey, self.hid, self.hpos, self.alist, self.apos,
                                         self.cnt, self.freel, self.epochs, self.rng, self.rng_mc, self.hist,
                                         self.hmom, self.bathr, self.barea, self.reem,
                                         float(left), float(t_stop), int(max(budget, 0)))
                if status != -2:
                    break
                self._grow()
        else:
            status = K.run_events(self.fs, self.fp, self.ip, self.acc, self.fpt, self.ipt, self.hkey,
                                  self.hid, self.hpos, self.alist, self.apos, self.nact, self.rng,
                                  self.hist, self.hmom, self.bathr, self.bathx, self.reem,
                                  float(collisions), float(t_stop), int(max_events))
        if status < 0:
            raise RuntimeError(
                f"MD event budget exceeded: {max_events} events without reaching {collisions} "
                f"needle collisions (a stall, e.g. an unresolved inelastic collapse; "
                f"try a larger collapse_speed)")
        return status

    def set_needle(self, vx: float, vy: float, omega: float) -> None:
        """Give the needle a new velocity and angular velocity now (re-plans every point)."""
        fs = self.fs
        t = fs[K.S_T]
        K._advance_needle(t, fs, self.acc)
        fs[K.S_VX], fs[K.S_VY], fs[K.S_OM] = vx, vy, omega
        fs[K.S_EXC] = 0.0
        if self.implicit:
            KI.conf_time(t, fs, self.fp)
            KI.replan_imp(t, fs, self.fp, self.acc, self.fpt, self.ipt, self.hkey, self.hid, self.hpos,
                          self.cnt, self.freel)
            return
        K._conf_time(t, fs, self.fp)
        K.replan_all(t, fs, self.fp, self.fpt, self.ipt, self.hkey, self.hid, self.hpos)
        K._exc_time(fs, self.fp)

    def reset_statistics(self) -> None:
        """Forget all averages (end of burn-in); the dynamical state is kept."""
        self.acc[:] = 0.0
        self.hist[:] = 0.0
        self.hmom[:] = 0.0
        self.bathr[:] = 0.0
        self.bathx[:] = 0.0
        if self.implicit:
            self.barea[:] = 0.0

    # --- snapshots (tests) ---------------------------------------------------------------
    def needle_state(self, t: float | None = None) -> dict:
        """Needle centre, velocity, angle and angular velocity at absolute time t (default now)."""
        fs = self.fs
        tr = (self.time if t is None else t) - fs[K.S_ORIGIN]
        dt = tr - fs[K.S_TN]
        return {"x": fs[K.S_X] + fs[K.S_VX] * dt, "y": fs[K.S_Y] + fs[K.S_VY] * dt,
                "vx": fs[K.S_VX], "vy": fs[K.S_VY], "theta": fs[K.S_TH] + fs[K.S_OM] * dt,
                "omega": fs[K.S_OM]}

    def points(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) and velocities (N, 2) of the simulated points at absolute time t
        (default now; the implicit mode: inner points and escapees)."""
        tr = (self.time if t is None else t) - self.fs[K.S_ORIGIN]
        fpt = self.fpt[self.ipt[:, KI.KIND] != KI.FREE] if self.implicit else self.fpt
        dt = tr - fpt[:, K.PT]
        pos = fpt[:, [K.PX, K.PY]] + fpt[:, [K.PVX, K.PVY]] * dt[:, None]
        return pos, fpt[:, [K.PVX, K.PVY]].copy()

    def total_energy(self) -> float:
        fs = self.fs
        m = self.scene.mass_ratio
        return (0.5 * (fs[K.S_VX] ** 2 + fs[K.S_VY] ** 2) + 0.5 * self.scene.inertia * fs[K.S_OM] ** 2
                + 0.5 * m * float(np.sum(self.fpt[:, K.PVX] ** 2 + self.fpt[:, K.PVY] ** 2)))

    def total_momentum(self) -> np.ndarray:
        fs = self.fs
        m = self.scene.mass_ratio
        return np.array([fs[K.S_VX] + m * self.fpt[:, K.PVX].sum(), fs[K.S_VY] + m * self.fpt[:, K.PVY].sum()])

