"""Layout of the MD kernels' state arrays: every index, what the field holds and its units.

Private module. A replica's state is a set of plain numpy arrays (so that it survives
between kernel calls and each piece can be tested alone); this module is the one place
that says what each column holds. Indices are numbered by :class:`_Fields` in the order
written, so a field is added by adding one line, and the fields that only one far-bath
mode uses follow the shared ones. Numba reads these module-level integers as compile-time
constants, and its cache of a kernel is renewed only when the kernel's own file changes,
not when an imported constant does: so a field is added at the end of its array (after
those of the far-bath modes, under "appended (shared)"), and no cached kernel's index moves.

Units: reduced units M = L = k_B = 1 (docs/physics.md); lengths in L, masses in M, the bath
temperature T in M L^2 per time unit squared, velocities in L per time unit, the time unit
that of the scene (L sqrt(M/T) at T = 1). Positions are in *window coordinates*: relative
to the current window centre, which the re-centrings move onto the needle (its absolute
position is S_SHIFTX, S_SHIFTY). Times are counted from the time origin S_ORIGIN, which
the kernels move forward now and then (``rebase``) to keep them small.

Arrays of a replica (N slots of bath points):

* ``fpt`` (N, NPF) float64 and ``ipt`` (N, NPI) int64: one bath point per row;
* ``fs`` (NFS,) float64: the needle and the times of the global events;
* ``fp`` (NFP,) float64 and ``ip`` (NIP,) int64: parameters, set by the Replica;
* ``acc`` (NACC,) float64: time integrals and counters, reset after the burn-in;
* ``cnt`` (NCNT,) int64: sizes of the lists below;
* ``hkey``, ``hid``, ``hpos`` (N,): the event heap (``_heap``), ``alist``, ``apos`` (N,): the
  list of active points and each point's position in it (-1 if inactive);
* implicit far bath: ``freel`` (N, NFREEL) int64, the slot lists, ``epochs`` (EPOCHS, NEP)
  float64, the ring of the last EPOCHS windows (re-centrings), and ``flights`` (F, NFL)
  float64, the ring of the needle's last free flights: F starts at FLIGHTS and doubles
  whenever the ring would otherwise drop a flight younger than S_HORIZON.

The kernels that touch many of them take them in named groups, NamedTuples that numba
compiles as tuples (:class:`Points`, :class:`Heap`, :class:`DiskBath`, :class:`Samples`,
:class:`Streams`); the kernels of the hot path take the few arrays they read.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

class _Fields:
    """Consecutive indices of one array, each given with what its field holds."""

    def __init__(self, array: str):
        self.array = array
        self.doc: list[str] = []

    def __call__(self, doc: str) -> int:
        self.doc.append(doc)
        return len(self.doc) - 1

    @property
    def size(self) -> int:
        return len(self.doc)


_FPT = _Fields("fpt[i, :]: point floats")
PX = _FPT("x of the point at time PT (L, window coordinates)")
PY = _FPT("y of the point at time PT (L, window coordinates)")
PVX = _FPT("x velocity of the point")
PVY = _FPT("y velocity of the point")
PT = _FPT("time at which (PX, PY) holds (the point is advanced lazily)")
PTW = _FPT("time at which the straight line reaches the window wall (re-emission; implicit: "
           "deletion)")
PTC = _FPT("time of the point's last contact with the needle")
PENT = _FPT("entries into the needle's disk (A_ENTER) before the point's last entry")
NPF = _FPT.size

_IPT = _Fields("ipt[i, :]: point ints")
ACT = _IPT("1 if active: within R_act of the needle, re-examined at every needle velocity change")
IND = _IPT("1 if inside the needle's disk |r| <= L/2 (contact prediction on)")
SIDE = _IPT("side of the needle the point is on, +1 (d > 0) or -1, read once at disk entry")
EVT = _IPT("kind of the point's pending event (EV_*)")
HIT = _IPT("1 if the point has hit the needle since it left a wall (its next collision is a "
           "recollision)")
CONT = _IPT("1 during a sustained contact (the last contact left the pair slower than v_c)")
WALLID = _IPT("which wall PTW refers to (0: an x wall, 1: a y wall)")
PHIT = _IPT("1 if the point has hit the needle during its current passage through the disk")
CROWD = _IPT("1 if another point was inside the disk when the point last entered it")
# the implicit far bath's own
KIND = _IPT("implicit: what the slot holds (FREE, TRACKED)")
NPI = _IPT.size

_FS = _Fields("fs[:]: the needle and the global event times")
S_X = _FS("x of the needle centre at time S_TN (L, window coordinates)")
S_Y = _FS("y of the needle centre at time S_TN (L, window coordinates)")
S_VX = _FS("x velocity of the needle centre")
S_VY = _FS("y velocity of the needle centre")
S_TH = _FS("needle angle theta at time S_TN (rad; axis u = (cos theta, sin theta))")
S_OM = _FS("needle angular velocity omega (rad per time unit)")
S_TN = _FS("time at which the needle state holds")
S_T = _FS("current time of the event loop")
S_ORIGIN = _FS("absolute time of the time origin (moved forward by ``rebase``)")
S_CAP = _FS("needle speed cap c assumed by the wake-up times")
S_TCONF = _FS("time at which the needle centre leaves its confinement region (a re-centring)")
S_TSAMP = _FS("time of the next needle histogram sample")
S_TBATH = _FS("time of the next bath profile sample")
S_SHIFTX = _FS("absolute x of the window centre (L)")
S_SHIFTY = _FS("absolute y of the window centre (L)")
S_EXC = _FS("needle displacement beyond c times the time since the last re-plan, int (|V| - c)+ dt (L)")
S_TEXC = _FS("time at which S_EXC would use up the slack P_SLACK (a re-plan)")
# the implicit far bath's own
S_TENTRY = _FS("implicit: time of the next fresh entry into the needle's disk (drawn at the "
               "needle's last velocity change)")
S_EUX = _FS("implicit: x velocity of the point of that fresh entry")
S_EUY = _FS("implicit: y velocity of the point of that fresh entry")
# added later (the implicit far bath's)
S_HORIZON = _FS("implicit: time the ring of flights must reach back from now: ``_bath_implicit``'s "
                "HORIZON_MARGIN times the longest any fresh entry's backward check has needed "
                "(time units)")
NFS = _FS.size

_FP = _Fields("fp[:]: float parameters")
P_HALFBOX = _FP("half-side B/2 of the window (L)")
P_HALF = _FP("half-length of the needle, L/2")
P_M = _FP("bath point mass m (M)")
P_I = _FP("needle moment of inertia I (M L^2)")
P_ALPHA = _FP("normal restitution alpha")
P_VC = _FP("collapse speed v_c: no contact leaves the pair separating slower (alpha < 1)")
P_T = _FP("bath temperature T")
P_RACT = _FP("radius R_act of the active zone around the needle centre (L)")
P_RWAKE = _FP("wake-up radius R_wake (L)")
P_WCONF = _FP("confinement of the needle centre: half-side W of the square |X|, |Y| <= W (L)")
P_DTS = _FP("time between needle histogram samples")
P_DTB = _FP("time between bath profile samples")
P_EPS = _FP("|side d| below which a receding point sits on the root just processed (L)")
P_HVMAX = _FP("range of the velocity histograms, [-P_HVMAX, P_HVMAX]")
P_HWMAX = _FP("range of the omega histogram, [-P_HWMAX, P_HWMAX]")
P_RMAX = _FP("outer radius of the bath profile around the needle (L)")
P_REBASE = _FP("time after which the time origin is moved to the current time")
P_CAP0 = _FP("speed cap in units of the needle's measured rms speed per component")
P_SLACK = _FP("slack R_wake - L/2 - 0.05 the wake-up times leave for the excess S_EXC (L; inf: "
              "no wake-ups)")
P_WSQ = _FP("half-side of the square of the wake-up test, W + R_wake (L; inf: no square)")
# the implicit far bath's own
P_DENS = _FP("implicit: bath density n (points per L^2)")
P_NMC = _FP("implicit: Monte Carlo candidates per bath profile sample")
# appended (shared): kept after the far-bath modes' fields so that no cached kernel's index moves
P_SIG = _FP("thermal speed sqrt(T/m) of a bath point per velocity component")
NFP = _FP.size

_IP = _Fields("ip[:]: int parameters")
I_WALLS = _IP("walls: 0 thermal, 1 specular")
I_HIST = _IP("1: sample the needle histograms")
I_NBIN = _IP("bins of each needle histogram")
I_NRB = _IP("radial bins of the bath profile")
I_BATH = _IP("1: sample the bath profile")
I_NX = _IP("bins of the slab profile across the window (explicit)")
# the implicit far bath's own
I_MARGIN = _IP("implicit: free slots kept before each event (fewer: the loop returns -2)")
# added later (the implicit far bath's)
I_RETURNS = _IP("implicit: 1 (the MD) a point that touched the needle is followed to the window wall "
                "and fresh entries are checked against the needle's past; 0 (the overlap-only MD) "
                "every point is forgotten when it leaves the disk and no entry is checked")
NIP = _IP.size

_ACC = _Fields("acc[:]: time integrals (over the needle's free flights) and counters")
A_TIME = _ACC("simulated time")
A_V2 = _ACC("int |V|^2 dt")
A_W2 = _ACC("int omega^2 dt")
A_COLL = _ACC("needle-point collisions (hops not counted)")
A_RECOLL = _ACC("recollisions: collisions with a point that hit the needle since its last wall")
A_CONTACT = _ACC("time spent in sustained contacts")
A_EVENTS = _ACC("point events processed")
A_WALLS = _ACC("wall events (implicit: touched points deleted at the wall)")
A_WAKES = _ACC("wake-up events")
A_REPLAN = _ACC("re-plans of every point (speed cap)")
A_RECENTRE = _ACC("re-centrings")
A_ANOM = _ACC("anomalies (contact off the segment, unknown event, no free slot): tests assert 0")
A_PXW = _ACC("x momentum given to the points by the walls (M L per time unit)")
A_PYW = _ACC("y momentum given to the points by the walls")
A_REG = _ACC("hops of sustained contacts (contacts raised to v_c arriving slower than 2 v_c)")
A_BATHN = _ACC("bath profile samples")
A_HISTN = _ACC("needle histogram samples")
A_REEMN = _ACC("re-emitted velocities kept in ``reem`` (explicit)")
A_RESCAN = _ACC("suspended contact searches resumed")
A_ENTER = _ACC("entries into the needle's disk")
A_ENTER_RET = _ACC("returning entries: of points that hit the needle since their emission "
                   "(since their last wall; the others are fresh)")
A_EKIN_FRESH = _ACC("sum over fresh entries of the point's kinetic energy m u^2/2 (M L^2 per "
                    "time unit squared)")
A_EKIN_RET = _ACC("sum over returning entries of m u^2/2")
A_INSIDE = _ACC("sum over entries of the points already inside the disk")
A_CROWDED = _ACC("entries with at least one other point inside the disk")
A_PASSAGES = _ACC("passages through the disk completed (exits)")
A_ENCOUNTERS = _ACC("encounters: completed passages with at least one contact (hops included)")
A_OVERLAPPED = _ACC("completed passages during which another point was inside the disk")
A_VN2 = _ACC("int (V.n)^2 dt, normal component")
A_VA2 = _ACC("int (V.u)^2 dt, axial component")
A_NOTAPP = _ACC("contacts reported with side g <= 0 at roundoff level")
A_EWALL = _ACC("energy given to the points by the walls")
# the implicit far bath's own
A_FRESH = _ACC("implicit: fresh-entry candidates (accepted by the thinning)")
A_FRESHREJ = _ACC("implicit: fresh-entry candidates rejected by the backward check (the line had "
                  "touched the needle since its emission)")
A_FORGET = _ACC("implicit: points forgotten as they left the disk (untouched ones; overlap-only "
                "MD: every one)")
A_RECDEL = _ACC("implicit: touched points deleted at a re-centring (outside the new window)")
A_TRACE = _ACC("implicit: past flights examined by the backward checks of the fresh entries")
A_LOOKBACK = _ACC("implicit: fresh entries whose backward check needed windows or flights older "
                  "than the rings keep (accepted)")
# appended (shared): kept after the far-bath modes' fields so that no cached kernel's index moves
A_FLUX = _ACC("int E|u - V| dt over the equilibrium bath's velocities u at the needle's velocity V "
              "(``needlebath._flux`` f1 times sd = sqrt(T/m); L): n L A_FLUX is the equilibrium "
              "number of entries into the needle's disk")
A_EFLUX = _ACC("int E[|u - V| m u^2/2] dt (f2 times m sd^3/2; M L^3 per time unit squared): n L "
               "A_EFLUX is the equilibrium kinetic energy brought into the disk")
NACC = _ACC.size

_CNT = _Fields("cnt[:]: list sizes")
C_NACT = _CNT("active points (length of alist)")
C_NIN = _CNT("points inside the needle's disk")
C_NFREE = _CNT("implicit: free slots (length of the free stack)")
C_NEPOCH = _CNT("implicit: windows since the start (the ring keeps the last EPOCHS)")
C_NLIVE = _CNT("implicit: tracked points (length of the live list)")
C_NFLIGHT = _CNT("implicit: needle flights since the start")
# added later (the implicit far bath's)
C_FLOLD = _CNT("implicit: the oldest flight the ring still holds (it holds C_FLOLD .. C_NFLIGHT - 1)")
NCNT = _CNT.size

_FREEL = _Fields("freel[:, k]: slot lists of the implicit far bath")
F_FREE = _FREEL("the stack of free slots (first cnt[C_NFREE] rows)")
F_LIVE = _FREEL("the list of tracked slots (first cnt[C_NLIVE] rows)")
F_LPOS = _FREEL("each slot's position in the live list (-1 if free)")
NFREEL = _FREEL.size

_EP = _Fields("epochs[k % EPOCHS, :]: window k of the implicit far bath (between two re-centrings)")
EP_X = _EP("absolute x of the window centre (L)")
EP_Y = _EP("absolute y of the window centre (L)")
EP_T0 = _EP("absolute time from which the window holds")
NEP = _EP.size
#: Windows kept in the ring (a power of two).
EPOCHS = 4096

_FL = _Fields("flights[k % FLIGHTS, :]: free flight k of the needle (between two velocity changes)")
FL_T0 = _FL("absolute start time of the flight")
FL_X = _FL("absolute x of the needle centre at FL_T0 (L)")
FL_Y = _FL("absolute y of the needle centre at FL_T0 (L)")
FL_VX = _FL("x velocity of the needle centre")
FL_VY = _FL("y velocity of the needle centre")
FL_TH = _FL("needle angle at FL_T0 (rad)")
FL_OM = _FL("needle angular velocity (rad per time unit)")
FL_BX0 = _FL("in the first flight of a block of FBLOCK: smallest absolute x of the needle centre "
             "over the block's flights (L)")
FL_BX1 = _FL("in the first flight of a block: largest x over the block's flights")
FL_BY0 = _FL("in the first flight of a block: smallest y over the block's flights")
FL_BY1 = _FL("in the first flight of a block: largest y over the block's flights")
FL_SX0 = _FL("in the first flight of a superblock of FSUPER blocks: smallest absolute x of the "
             "needle centre over its flights (L)")
FL_SX1 = _FL("in the first flight of a superblock: largest x over its flights")
FL_SY0 = _FL("in the first flight of a superblock: smallest y over its flights")
FL_SY1 = _FL("in the first flight of a superblock: largest y over its flights")
NFL = _FL.size
#: Flights the ring starts with (a power of two; it doubles when it covers less than
#: S_HORIZON), flights per block of its index and blocks per superblock (the backward
#: check skips whole superblocks, then whole blocks, whose needle positions the line never
#: came near).
FLIGHTS = 16384
FBLOCK = 16
FSUPER = 16
#: The largest ring of flights (120 bytes a flight: 1 GB).
MAX_FLIGHTS = 2 ** 23

_EV = _Fields("ipt[i, EVT]: a point's pending event")
EV_WALL = _EV("the point's line leaves its region at PTW (see PTW)")
EV_WAKE = _EV("an inactive point may have come within R_wake of the needle: activate if within R_act")
EV_ENTER = _EV("an active point enters the needle's disk")
EV_EXIT = _EV("a point leaves the needle's disk with no contact before")
EV_CONTACT = _EV("a contact with the needle")
EV_DEACT = _EV("an active point leaves the active zone with no disk entry ahead")
EV_RESCAN = _EV("a contact search suspended after MAXIT steps resumes")
EV_NONE = _EV("no event (a free slot, keyed +inf)")
NEV = _EV.size

_G = _Fields("global events of the loop, in the order ties between them are broken")
G_STOP = _G("the stop time of the call")
G_HIST = _G("a needle histogram sample (S_TSAMP)")
G_BATH = _G("a bath profile sample (S_TBATH)")
G_ENTRY = _G("implicit: a fresh point enters the needle's disk (S_TENTRY)")
G_REPLAN = _G("a re-plan of every point: the needle's excess displacement used up the slack (S_TEXC)")
G_RECENTRE = _G("a re-centring: the needle centre leaves its confinement (S_TCONF)")
NG = _G.size

_KIND = _Fields("ipt[i, KIND]: what a slot of the implicit far bath holds")
FREE = _KIND("nothing (its event is EV_NONE, keyed +inf)")
TRACKED = _KIND("a point inside the needle's disk, or one that has touched the needle since its "
                "emission (until the window wall)")
NKIND = _KIND.size


# ---- the groups of arrays the kernels take ---------------------------------------------------
class Points(NamedTuple):
    """The bath points' tables, one row a slot (N slots)."""

    floats: np.ndarray
    """``fpt``, (N, NPF) float64: positions (L), velocities (L per time unit), times (PX ... PENT)."""
    ints: np.ndarray
    """``ipt``, (N, NPI) int64: flags, side, pending event (ACT ... KIND)."""
    active: np.ndarray
    """``alist``, (N,) int64: the active points (the first cnt[C_NACT])."""
    active_pos: np.ndarray
    """``apos``, (N,) int64: each point's position in ``active`` (-1 if inactive)."""


class Heap(NamedTuple):
    """The event queue (``_heap``): a 4-ary min-heap of the N slots keyed by their next
    event time (time units, from S_ORIGIN)."""

    key: np.ndarray
    """``hkey``, (N,) float64: the key at each heap position (the smallest at 0)."""
    point: np.ndarray
    """``hid``, (N,) int64: the slot at each heap position."""
    position: np.ndarray
    """``hpos``, (N,) int64: each slot's heap position."""


class DiskBath(NamedTuple):
    """The implicit far bath's own arrays (the needle-disk bath, ``_bath_implicit``);
    arrays of no rows in the explicit mode."""

    slots: np.ndarray
    """``freel``, (N, NFREEL) int64: the stack of free slots and the list of tracked ones."""
    epochs: np.ndarray
    """(EPOCHS, NEP) float64: the ring of the last EPOCHS windows (absolute centre, L;
    absolute start time)."""
    flights: np.ndarray
    """(F, NFL) float64: the ring of the needle's last free flights (F a power of two)."""


class Samples(NamedTuple):
    """What the loop samples besides ``acc``: histograms and bath profiles (sums over samples)."""

    hist: np.ndarray
    """(3, I_NBIN) float64: counts of v.n, v.u and omega in their bins."""
    hmom: np.ndarray
    """(3, 2) float64: sums of x^2 and x^4 of the same three."""
    radial: np.ndarray
    """(I_NRB, 2) float64: points and their kinetic energy (M L^2 per time unit squared) in
    annuli of width P_RMAX / I_NRB around the needle."""
    slabs: np.ndarray
    """(I_NX, 2) float64: the same in slabs across the window (explicit far bath)."""
    area: np.ndarray
    """(I_NRB,) float64: area of each annulus summed over samples (L^2; implicit far bath)."""
    reemitted: np.ndarray
    """(k, 2) float64: the first k (normal, tangential) velocities the thermal walls re-emit
    (explicit far bath; A_REEMN of them filled)."""


class Streams(NamedTuple):
    """The replica's two generator states (uint64[4], ``needlebath._rng``)."""

    dynamics: np.ndarray
    """The dynamics' stream."""
    profile: np.ndarray
    """The Monte Carlo part of the implicit bath profile (so that the dynamics does not
    depend on whether the profile is sampled)."""
