"""What the MD needs from a scene before it runs: the window, the far-bath geometry, the
burn-in, and the checks of its inputs (all lengths in units of L)."""

from __future__ import annotations

import math


from needlebath._contact import DEFAULT_COLLAPSE_SPEED, default_collapse_speed
from needlebath.limits import MAX_REPLICAS, check_collapse_speed, check_count, check_workers
from needlebath.scene import InputError, Scene, check_number

__all__ = ["DEFAULT_BOX", "MIN_BOX", "DEFAULT_COLLAPSE_SPEED", "DEFAULT_FAR_BATH", "FAR_BATHS", "default_burn_in"]

#: Default side of the bath window in units of L. Points leaving the needle are
#: thermalised at the window's walls, so the window must hold the scattered points that
#: the needle can still catch up with (tests/test_md_slow.py holds 20 L against 40 L; the
#: recollision fraction and gamma_R move by a few 0.1 % from 10 L to 40 L, README).
DEFAULT_BOX = 20.0
#: Smallest window side accepted (the needle must stay B/4 - L/2 >= 0.75 L from the walls).
MIN_BOX = 5.0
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
NEEDLE_SPEED_CAP_IMPLICIT = 2.0  # the needle-disk bath (few tracked points)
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
#: points inside the needle's disk and those that have touched the needle, until the window's
#: wall (the needle-disk bath, explicit_md._bath_implicit).
FAR_BATHS = ("implicit", "explicit")
#: Default far-bath mode (thermal walls; specular walls run "explicit"). The implicit
#: mode costs about the same per collision in any window, and less than the explicit one
#: already in a 10 L window (benchmarks/bench_md.py).
DEFAULT_FAR_BATH = "implicit"
#: Implicit far bath below this density: every tracked point is active (re-examined after
#: each needle collision; no wake-ups, no re-plans). There are few of them, and in a dilute
#: bath the needle's long flights would need many re-plans (benchmarks/bench_md.py).
ALL_ACTIVE_BELOW = 0.5
#: Outer radius of the implicit mode's bath profile (units of L; at most B/4).
PROFILE_RANGE = 2.5


def check_inputs(scene, replicas, workers, box, walls, collapse_speed, min_replicas=1):
    """The inputs of a run or a relaxation, checked.

    Parameters
    ----------
    scene : Scene
        The scene (its density n L^2 and the window give the number of bath points).
    replicas : int
        Independent replicas, at least ``min_replicas``.
    workers : int or None
        Threads (None: every core this process may use).
    box : float or None
        Window side in units of L, at least :data:`MIN_BOX` (None: :data:`DEFAULT_BOX`).
    walls : {"thermal", "specular"}
        The window's walls.
    collapse_speed : float or None
        v_c in units of sqrt(T/M); None: :func:`needlebath._contact.default_collapse_speed`
        of the scene's alpha and m/M.
    min_replicas : int
        The fewest replicas accepted (an ensemble relaxation needs 2).

    Returns
    -------
    tuple
        (replicas, workers, box, v_c): the replicas and workers as ints, the window side in
        L, the collapse speed in sqrt(T/M).

    Raises
    ------
    InputError
        An input out of its range, or a window holding fewer than 0.5 or more than
        :data:`MAX_POINTS` bath points on average.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a needlebath.Scene, got {type(scene).__name__}")
    replicas = check_count("replicas", replicas, min_replicas, MAX_REPLICAS)
    workers = check_workers(workers)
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
    if collapse_speed is None:
        collapse_speed = default_collapse_speed(scene.restitution, scene.mass_ratio)
    vc = check_collapse_speed(collapse_speed, scene.restitution)
    return replicas, workers, box, vc


def default_burn_in(scene: Scene, box: float) -> int:
    """Needle collisions discarded per replica.

    Long enough for (a) the needle's energy to relax, ~ (M+m)^2/(2 m M) collisions per
    e-fold (ten e-folds), and (b) the bath in the window to be renewed by the walls
    (three crossings of the box at the thermal speed, converted to collisions with the
    Boltzmann rate n L sqrt(2T/pi) sqrt(1/m + 1/M)).

    Parameters
    ----------
    scene : Scene
        The scene: m/M, density n L^2, temperature T.
    box : float
        Window side in units of L.

    Returns
    -------
    int
        Collisions, at least 500.
    """
    m = scene.mass_ratio
    relax = 10.0 * (1.0 + m) ** 2 / (2.0 * m)
    rate = scene.density * math.sqrt(2.0 * scene.temperature / math.pi) * math.sqrt(1.0 / m + 1.0)
    crossing = 3.0 * box / math.sqrt(scene.temperature / m) * rate
    return int(max(500.0, relax, crossing))


def _profile_range(box, implicit):
    """Outer radius of the bath profile: B/4 (annuli inside the window), and in the implicit
    mode at most :data:`PROFILE_RANGE` (the untracked bath outside the needle's disk is
    integrated by Monte Carlo, at a cost that grows with the area)."""
    return min(0.25 * box, PROFILE_RANGE) if implicit else 0.25 * box


def _check_far_bath(far_bath, walls, box):
    if far_bath is None:
        if DEFAULT_FAR_BATH == "implicit" and walls == "thermal":
            return "implicit"
        return "explicit"
    if far_bath not in FAR_BATHS:
        raise InputError(f"far_bath must be 'implicit' or 'explicit', got {far_bath!r}")
    if far_bath == "implicit":
        if walls != "thermal":
            raise InputError("far_bath='implicit' needs thermal walls; use far_bath='explicit' "
                             "with specular walls")
    return far_bath


def _check_returns(returns, far_bath):
    """``returns`` as a bool; False (the overlap-only MD) only with the implicit far bath."""
    if not isinstance(returns, bool):
        raise InputError(f"returns must be True or False, got {returns!r}")
    if not returns and far_bath != "implicit":
        raise InputError("returns=False (the overlap-only MD) needs far_bath='implicit' and thermal walls")
    return bool(returns)

