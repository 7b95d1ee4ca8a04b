"""Event-driven MD of one hard needle among non-interacting bath points (public API).

The needle (mass M = 1, length L = 1, inertia I) moves among point particles of mass m
at density n inside a square window of side ``box`` (units of L) whose walls are
thermal (flux-weighted re-emission at the bath temperature T, PHYSICS.md) or specular
(for conservation tests). Points do not interact with each other; needle-point
collisions follow the rule of PHYSICS.md with restitution alpha. The window is
re-centred on the needle whenever the needle centre has moved a quarter of a box
side from the window's centre (implicit mode: :data:`CONFINE_IMPLICIT`), so the needle
never comes near a wall however far it drifts.

Far bath (``far_bath``). Bath points do not interact with each other, and a thermally
re-emitted point is a fresh equilibrium point, so with ``"implicit"`` only the
points inside a disk R of radius :data:`R_INNER` around the window centre (which
contains the needle's confinement disk of radius :data:`CONFINE_IMPLICIT` plus L/2)
are simulated, together with those that left R until they reach the wall; fresh points
are injected at the boundary of R with the equilibrium inward flux, and filled into the
newly covered part of R at a re-centring, except those whose straight backward path is
one the simulation tracks (``explicit_md._implicit``). The cost per collision then hardly
depends on the box; it is the default (:data:`DEFAULT_FAR_BATH`) with thermal walls.
``"explicit"`` simulates every point of the window (and is the mode of specular walls).

gamma_T = M <v^2>_t / (2T) and gamma_R = I <omega^2>_t / T are exact time averages over
free flights (PHYSICS.md: averages at collisions are biased). Error bars follow the
DSMC's rule (``dsmc.solver``): the standard error over independent replicas with at
least :data:`needlebath.dsmc.solver.FEW_REPLICAS` replicas; with fewer, the larger of it and the pooled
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

import dataclasses
import math
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from needlebath.result import Cost, EnsembleRelaxation, Estimate, Histogram, Provenance, record
from needlebath.scene import InputError, Scene, check_number, check_times

from needlebath.dsmc.analysis import blocking, blocking_plateau
from needlebath.dsmc.solver import choose_error_bar

from . import _implicit as KI
from . import _kernel as K

__all__ = ["MDResult", "BathProfile", "run", "relax", "Replica", "DEFAULT_BOX", "DEFAULT_COLLAPSE_SPEED",
           "MIN_BOX", "DEFAULT_FAR_BATH", "FAR_BATHS"]

#: Default side of the bath window in units of L. Points leaving the needle are
#: thermalised at the window's walls, so the window must hold the scattered points that
#: the needle can still catch up with: at alpha = 0.5, M = m, n L^2 = 1 (implicit bath,
#: 2e6 collisions, 8 replicas) the recollision fraction is 47.46(4) % in 10 L, 47.65(6) % in
#: 20 L and 47.78(5) % in 40 L (gamma_R 0.4199(7), 0.4182(8), 0.4170(6)); an earlier build
#: gave 47.50(4), 47.74(5), 47.75(2) %. tests/test_md_slow.py checks 20 L against 40 L.
#: The implicit bath costs about the same per collision in any window.
DEFAULT_BOX = 20.0
#: Smallest window side accepted (the needle must stay B/4 - L/2 >= 0.75 L from the walls).
MIN_BOX = 5.0
#: Default regularisation speed v_c of inelastic collapse (units of sqrt(T/M)).
DEFAULT_COLLAPSE_SPEED = 1e-2
#: Largest number of bath points per replica.
MAX_POINTS = 5_000_000
#: Radius of the active zone around the needle centre, and the wake-up radius (units of L).
R_ACTIVE = 2.0
R_WAKE = 1.25
#: Needle speed cap assumed by the wake-up times, in units of the needle's measured
#: rms speed per component. The needle may exceed it: its excess displacement is
#: integrated exactly and all points are re-planned before it uses up the slack
#: R_WAKE - L/2 - 0.05 (so no point is ever inside the needle's disk unexamined).
#: A low cap means few wake-ups but frequent O(N) re-plans: low for small windows.
NEEDLE_SPEED_CAP = 1.5
NEEDLE_SPEED_CAP_LARGE = 2.5  # windows with more than 1000 points
#: Histogram ranges (in sqrt(T/M) for velocities, sqrt(T/I) for omega) and bins.
HIST_RANGE = 6.0
HIST_BINS = 60
#: Radial bins of the bath profile, out to B/4 (annuli entirely inside the window).
BATH_BINS = 20
BOX_BINS = 20
#: Stretches of equal numbers of collisions per replica whose integrals are kept for the
#: blocking error (the accumulators are read between kernel calls: same trajectory, bit
#: for bit, whatever the number). 2048 stretches leave >= 32 blocks up to blocks of 64.
SNAPSHOTS = 2048
#: Re-emitted velocities kept per replica for the statistical test of the walls.
REEMIT_KEEP = 4000
#: Far-bath modes: "explicit" simulates every point of the window; "implicit" only the
#: points inside the disk R around the centre and the escapees (explicit_md._implicit).
FAR_BATHS = ("implicit", "explicit")
#: Default far-bath mode (thermal walls; specular walls run "explicit"). The implicit
#: mode costs about the same per collision in any window, and less than the explicit one
#: already in a 10 L window (benchmarks/bench_md.py).
DEFAULT_FAR_BATH = "implicit"
#: Implicit far bath: radius W_c of the needle's confinement disk and radius R_in of the
#: explicit region R for n L^2 >= DILUTE (W_c + L/2 = 1.2 L < R_in: the needle's disk stays
#: in R; R_in + W_c = 1.92 L < R_ACTIVE: every point in R is active). Small is fast: the
#: events per collision grow with R_in, re-centrings with 1/W_c (_implicit_geometry).
CONFINE_IMPLICIT = 0.7
R_INNER = 1.22
#: Below this density the confinement radius grows like n^(-1/2) (see _implicit_geometry).
DILUTE = 0.1
#: Outer radius of the implicit mode's bath profile (units of L; at most B/4).
PROFILE_RANGE = 2.5


@dataclasses.dataclass(frozen=True)
class BathProfile:
    """Bath density and temperature against distance from the needle centre (time averages)."""

    radii: np.ndarray
    """Bin centres, shape (nbins,), units of L."""
    density: np.ndarray
    """Number density n(r) / n (1 far from the needle), shape (nbins,)."""
    density_err: np.ndarray
    """Standard error over replicas, shape (nbins,)."""
    temperature: np.ndarray
    """Kinetic temperature m <v^2>/2 of the points in each bin over T, shape (nbins,)."""
    temperature_err: np.ndarray
    """Standard error over replicas, shape (nbins,)."""
    box_x: np.ndarray
    """Centres of slabs across the window (x in units of L), shape (nslabs,)."""
    box_density: np.ndarray
    """Density of each slab over n (uniform: 1), shape (nslabs,)."""
    box_density_err: np.ndarray
    """Standard error over replicas."""
    box_temperature: np.ndarray
    """Kinetic temperature of each slab over T."""
    box_temperature_err: np.ndarray
    """Standard error over replicas."""


@dataclasses.dataclass(frozen=True)
class MDResult:
    """Result of :func:`run` (time averages over all replicas after burn-in)."""

    scene: Scene
    gamma_T: Estimate
    """Translational temperature ratio M <v^2>/(2T) (2 degrees of freedom)."""
    gamma_R: Estimate
    """Rotational temperature ratio I <omega^2>/T."""
    cost: Cost
    provenance: Provenance
    box: float
    """Window side in units of L."""
    walls: str
    """``thermal`` or ``specular``."""
    far_bath: str
    """``implicit`` (only the points near the needle are simulated) or ``explicit``."""
    collapse_speed: float
    """Regularisation speed v_c of inelastic collapse (units of sqrt(T/M))."""
    burn_in: int
    """Needle collisions discarded per replica before averaging."""
    recollision_fraction: Estimate
    """Fraction of collisions (hops excluded) with points that already hit the needle since
    their last wall contact: the bounces of a collapse sequence and two-body recollisions."""
    contact_time_fraction: Estimate
    """Fraction of time in sustained contact (a point hopping with normal speed <= v_c)."""
    hops_per_collision: Estimate
    """Regularised contacts (outgoing normal speed raised to v_c) per collision."""
    gamma_normal: Estimate
    """M <v_n^2>_t / T for the velocity component normal to the needle."""
    gamma_axial: Estimate
    """M <v_a^2>_t / T for the component along the needle."""
    bath: BathProfile | None
    histograms: dict | None
    """``v_normal``, ``v_axial``, ``omega`` -> :class:`needlebath.result.Histogram`, or None."""
    reemitted: np.ndarray | None
    """Re-emitted (normal, tangential) velocities from the thermal walls, shape (k, 2)."""
    diagnostics: dict
    """Event counts per collision, re-plans, re-centrings, anomalies (all should be 0)."""
    replica_gamma_T: np.ndarray
    replica_gamma_R: np.ndarray
    error_bars: dict = dataclasses.field(default_factory=dict)
    """Per quantity (``gamma_T``, ``gamma_R``, ``gamma_normal``, ``gamma_axial``,
    ``recollision_fraction``, ``contact_time_fraction``, ``hops_per_collision``):
    ``method`` ("replicas" or "blocking": which error is reported), ``degrees_of_freedom``,
    ``replica_error``, ``blocking_error``, their ``ratio`` and ``converged`` (a blocking
    plateau was found in every replica)."""
    warnings: tuple = ()
    """Readable warnings about the error bars (disagreeing estimates, unconverged blocking)."""

    def to_dict(self) -> dict:
        bath = None
        if self.bath is not None:
            bath = {"radii": self.bath.radii, "density": self.bath.density,
                    "density_err": self.bath.density_err, "temperature": self.bath.temperature,
                    "temperature_err": self.bath.temperature_err}
        return record(
            self.scene, self.provenance, self.gamma_T, self.gamma_R, self.cost,
            box=self.box, walls=self.walls, far_bath=self.far_bath, burn_in=self.burn_in,
            collapse_speed=self.collapse_speed,
            recollision_fraction=self.recollision_fraction.value,
            recollision_fraction_err=self.recollision_fraction.error,
            contact_time_fraction=self.contact_time_fraction.value,
            contact_time_fraction_err=self.contact_time_fraction.error,
            hops_per_collision=self.hops_per_collision.value,
            gamma_normal=self.gamma_normal.value, gamma_normal_err=self.gamma_normal.error,
            gamma_axial=self.gamma_axial.value, gamma_axial_err=self.gamma_axial.error,
            bath=bath, diagnostics=self.diagnostics,
            histograms=self.histograms, error_bars=self.error_bars, warnings=list(self.warnings),
        )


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


# ------------------------------------------------------------------------------------------
def _check_inputs(scene, collisions, replicas, workers, box, walls, collapse_speed, min_replicas=1):
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a needlebath.Scene, got {type(scene).__name__}")
    for name, value, low, high in (("collisions", collisions, 1, 10**12),
                                   ("replicas", replicas, min_replicas, 100_000),
                                   ("workers", workers, 1, 1024)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            if isinstance(value, float) and math.isfinite(value) and value == int(value):
                value = int(value)
            else:
                raise InputError(f"{name} must be a whole number, got {value!r}")
        if not low <= value <= high:
            raise InputError(f"{name} must be in [{low}, {high:g}], got {value}")
    if walls not in ("thermal", "specular"):
        raise InputError(f"walls must be 'thermal' or 'specular', got {walls!r}")
    box = DEFAULT_BOX if box is None else check_number("box (units of L)", box, low=MIN_BOX,
                                                        low_open=False, high=1e4)
    npts = scene.density * box * box
    if npts > MAX_POINTS:
        raise InputError(f"density x box^2 = {npts:.3g} bath points per replica is more than "
                         f"{MAX_POINTS:g}; use a smaller box or density")
    if npts < 0.5:
        raise InputError(f"density x box^2 = {npts:.3g}: the window holds no bath point; "
                         f"use a larger box or density")
    vc = check_number("collapse_speed", collapse_speed, low=0.0, high=1.0, low_open=False)
    if vc == 0.0 and scene.restitution < 1.0:
        raise InputError("collapse_speed must be > 0 when restitution < 1: without it an "
                         "inelastic collapse on the needle's leading face would stall the run")
    return int(collisions), int(replicas), int(workers), box, vc


def default_burn_in(scene: Scene, box: float) -> int:
    """Needle collisions discarded per replica.

    Long enough for (a) the needle's energy to relax, ~ (M+m)^2/(2 m M) collisions per
    e-fold (ten e-folds), and (b) the bath in the window to be renewed by the walls
    (three crossings of the box at the thermal speed, converted to collisions with the
    Boltzmann rate n L sqrt(2T/pi) sqrt(1/m + 1/M)).
    """
    m = scene.mass_ratio
    relax = 10.0 * (1.0 + m) ** 2 / (2.0 * m)
    rate = scene.density * math.sqrt(2.0 * scene.temperature / math.pi) * math.sqrt(1.0 / m + 1.0)
    crossing = 3.0 * box / math.sqrt(scene.temperature / m) * rate
    return int(max(500.0, relax, crossing))


def _implicit_geometry(density, box):
    """(W_c, R_in) of the implicit far bath: the radius of the needle's confinement disk
    and of the explicit region R. W_c = CONFINE_IMPLICIT for n L^2 >= DILUTE and grows like
    n^(-1/2) below: the needle flies farther between collisions in a dilute bath, and a
    re-centring costs about as much as an event (at n L^2 = 0.01: 2.2 L, 25 instead of 81
    re-centrings per collision, half the cost). R_in - W_c = R_INNER - CONFINE_IMPLICIT
    (0.52 L: the needle's disk stays in R) and R lies inside the window."""
    w = CONFINE_IMPLICIT * math.sqrt(max(1.0, DILUTE / density))
    w = min(w, 0.5 * box - (R_INNER - CONFINE_IMPLICIT))
    return w, w + (R_INNER - CONFINE_IMPLICIT)


def _profile_range(box, implicit):
    """Outer radius of the bath profile: B/4 (annuli inside the window), and in the implicit
    mode at most :data:`PROFILE_RANGE` (the part of an annulus outside R is integrated by
    Monte Carlo, at a cost that grows with its area)."""
    return min(0.25 * box, PROFILE_RANGE) if implicit else 0.25 * box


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
        standard error with >= :data:`needlebath.dsmc.solver.FEW_REPLICAS` replicas; with fewer, the larger of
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
        Default: :data:`DEFAULT_FAR_BATH` where it applies (thermal walls and box >= 2
        R_INNER), otherwise ``explicit``; the mode that ran is recorded in the result.
        ``explicit``: every point of the window is simulated (cost per collision grows
        like the box side). ``implicit``: only the points inside a disk of radius
        :data:`R_INNER` around the window centre (which contains the needle's
        confinement disk, radius :data:`CONFINE_IMPLICIT`, plus L/2) and the points
        that left it, until they reach the wall; fresh equilibrium points are injected
        at the disk's boundary with the equilibrium inward flux (module
        ``explicit_md._implicit``). Thermal walls only. The bath profiles, out to
        min(B/4, R_INNER + W_c) from the needle, count the tracked points and add the
        untracked bath outside R by Monte Carlo (``_implicit.bath_sample_imp``); the
        slab profile across the window is not sampled (NaN).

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
    rep = Replica(Scene(0.5, density=0.2), 2 * R_INNER, "thermal", np.random.SeedSequence(0), 0.01,
                  histograms=True, bath=True, far_bath="implicit")
    rep.advance(5)
    rep._grow()
    rep.advance(5)
    _WARM = True


def _check_far_bath(far_bath, walls, box):
    if far_bath is None:
        if DEFAULT_FAR_BATH == "implicit" and walls == "thermal" and box >= 2 * R_INNER:
            return "implicit"
        return "explicit"
    if far_bath not in FAR_BATHS:
        raise InputError(f"far_bath must be 'implicit' or 'explicit', got {far_bath!r}")
    if far_bath == "implicit":
        if walls != "thermal":
            raise InputError("far_bath='implicit' needs thermal walls; use far_bath='explicit' "
                             "with specular walls")
        if box < 2 * R_INNER:
            raise InputError(f"far_bath='implicit' needs box >= {2 * R_INNER:g} L (the window must "
                             f"contain the explicit disk of radius {R_INNER:g} L), got {box:g}")
    return far_bath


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
            "injections_per_unit_time": float(A[:, KI.A_INJ].sum()) / tt,
            "injection_rate_expected": float(reps[0].fs[KI.S_RATE]),
            "injections_rejected_fraction": float(A[:, KI.A_INJREJ].sum()) / max(float(A[:, KI.A_INJ].sum()), 1),
            "fill_points_per_recentring": float(A[:, KI.A_FILL].sum()) / max(float(A[:, K.A_RECENTRE].sum()), 1),
            "fill_rejected_fraction": float(A[:, KI.A_FILLREJ].sum()) / max(float(A[:, KI.A_FILL].sum()), 1),
            "escapes_per_collision": float(A[:, KI.A_LEAVE].sum()) / max(ncoll, 1),
            "reentries_per_collision": float(A[:, KI.A_REENTER].sum()) / max(ncoll, 1),
            "lookback_overflows": int(A[:, KI.A_LOOKBACK].sum()),
            "lookback_overflow_fraction": float(A[:, KI.A_LOOKBACK].sum())
            / max(float(A[:, KI.A_INJ].sum() + A[:, KI.A_FILL].sum()), 1),
            "explicit_disk_radius": float(reps[0].fp[KI.P_RIN]),
            "confinement_radius": float(reps[0].fp[K.P_WCONF]),
        })
    profile = None
    if bath:
        n = scene.density
        rmax = _profile_range(box, far_bath == "implicit")
        redges = np.linspace(0, rmax, BATH_BINS + 1)
        if far_bath == "implicit":
            # tracked points plus the Monte Carlo integral of the untracked bath, over
            # the time-integrated area of each annulus (see _implicit.bath_sample_imp)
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
    (:func:`needlebath.dsmc.solver.choose_error_bar`). The value is the plain mean over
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
