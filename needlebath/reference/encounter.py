"""Plain, slow reference of the encounter operator (:mod:`needlebath.dsmc.encounter`).

Nothing here is used by :func:`needlebath.dsmc.run`. It draws the same random numbers as
the numba kernel (:class:`needlebath._rng.PyXoshiro`, the bit-identical twin of the
kernels' generator) in the same order, but follows each encounter with the MD's plain
two-body reference (:func:`needlebath.reference.contact.two_body_encounter`: a fine
grid scan for the first contact, independent of the Frenkel-Maguire stepping, and the
collision rule with the collapse regularisation written out plainly). So the tests can
hold the kernel against it encounter by encounter on the same random numbers.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._rng import PyXoshiro
from needlebath.reference.contact import two_body_encounter
from needlebath.scene import L

__all__ = ["entry_position", "encounter", "EncounterReference"]

HALF = 0.5 * L


def entry_position(w, b):
    """Where a point enters the needle's disk |r| <= L/2.

    The entry point is -sqrt(R^2 - b^2) w/|w| + b e_perp, with R = L/2 and
    e_perp = (-w_y, w_x)/|w|.

    Parameters
    ----------
    w : sequence of float
        The point's velocity relative to the needle's centre (point minus needle), shape
        (2,), nonzero, in sqrt(T/M).
    b : float
        The impact parameter, in L, with abs(b) <= L/2 (beyond, the point enters at
        b e_perp).

    Returns
    -------
    numpy.ndarray
        The entry position relative to the needle's centre, shape (2,), in L.
    """
    w = np.asarray(w, dtype=float)
    e = w / math.sqrt(float(w @ w))
    s = math.sqrt(max(HALF * HALF - b * b, 0.0))
    return -e * s + b * np.array([-e[1], e[0]])


def encounter(v, omega, u, b, theta, *, restitution, collapse_speed, m, inertia, grid=40_001):
    """One encounter by plain stepping (:func:`~needlebath.reference.contact.two_body_encounter`).

    The needle sits at the origin; the point enters its disk at :func:`entry_position` and the
    two move alone until the point has left the disk.

    Parameters
    ----------
    v : sequence of float
        The needle's velocity, shape (2,), in sqrt(T/M).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    u : sequence of float
        The entering point's velocity, shape (2,), in sqrt(T/M).
    b : float
        The impact parameter, in L.
    theta : float
        The needle's angle at entry (rad).
    restitution : float
        Normal restitution coefficient alpha.
    collapse_speed : float
        v_c of the collapse regularisation, in sqrt(T/M).
    m : float
        The point's mass m/M.
    inertia : float
        The needle's moment of inertia I, in M L^2.
    grid : int
        Grid times of each first-contact scan.

    Returns
    -------
    tuple
        (v', omega', u', contacts): the needle's and the point's velocities after the
        encounter, and ``contacts``, the list of (t, lam, kind, gout) of every contact.
    """
    v = np.asarray(v, dtype=float)
    u = np.asarray(u, dtype=float)
    p = entry_position(u - v, b)
    contacts, final = two_body_encounter(np.zeros(2), v, theta, omega, p, u, restitution=restitution,
                                         collapse_speed=collapse_speed, m=m, inertia=inertia,
                                         t_end=1e9, grid=grid)
    return final["v"], final["omega"], final["point_v"], contacts


class EncounterReference:
    """The operator's stationary run, one encounter with a contact at a time.

    Attributes ``v``, ``omega``, ``time``, ``sum_et``, ``sum_er`` (time integrals of
    M v^2/(2T) and I omega^2/(2T)), ``entries``, ``hits`` (entries with a contact),
    ``collisions``, ``recollisions``, ``hops``, ``contacts``.

    Parameters
    ----------
    density : float
        The bath density n L^2.
    mass_ratio : float
        The point's mass m/M.
    inertia : float
        The needle's moment of inertia I, in M L^2.
    restitution : float
        Normal restitution coefficient alpha.
    temperature : float
        The bath temperature T.
    collapse_speed : float
        v_c of the collapse regularisation, in sqrt(T/M).
    v : sequence of float
        The needle's initial velocity, shape (2,), in sqrt(T/M).
    omega : float
        Its initial angular velocity, in sqrt(T/M) / L.
    rng_state : array_like
        A generator state (uint64[4]) shared with nothing else.
    grid : int
        Grid times of each first-contact scan.
    arrivals : sequence of (float, float), optional
        The arrival processes as (density, temperature) pairs in the kernel's draw order
        (the fed rung's returning points, then its fresh ones; a zero density is not
        drawn); None for the equilibrium bath (density n, temperature T).
    """

    def __init__(self, density, mass_ratio, inertia, restitution, temperature, collapse_speed,
                 v, omega, rng_state, grid=40_001, arrivals=None):
        self.n, self.m, self.inertia, self.alpha, self.temp = density, mass_ratio, inertia, restitution, temperature
        # the arrival processes (density, temperature), in the order the kernel draws them:
        # the fed rung's returning points, then its fresh ones; a zero density is not drawn
        self.processes = [(density, temperature)] if arrivals is None else list(arrivals)
        self.vc = collapse_speed
        self.v = np.array(v, dtype=float)
        self.omega = float(omega)
        self.rng = PyXoshiro(rng_state)
        self.grid = grid
        self.time = self.sum_et = self.sum_er = 0.0
        self.entries = self.hits = self.collisions = self.recollisions = self.hops = self.contacts = 0
        self.theta0 = 0.0

    def _candidate(self, speed, sd, mean_u):
        """A point velocity from the mixture ~ (|v| + |u|) phi(u) (as the kernel draws it)."""
        r = self.rng
        if r.uniform() * (speed + mean_u) < speed:
            ux = sd * r.normal()
            uy = sd * r.normal()
            return np.array([ux, uy]), math.sqrt(ux * ux + uy * uy)
        a, c, d = r.normal(), r.normal(), r.normal()
        s = sd * math.sqrt(a * a + c * c + d * d)
        phi = 2.0 * math.pi * r.uniform()
        return np.array([s * math.cos(phi), s * math.sin(phi)]), s

    def _entry(self, n, temp):
        """The wait to the next entry of a flux-Maxwellian bath at density ``n`` and
        temperature ``temp``, and the entering point's velocity, by thinning."""
        r = self.rng
        sd = math.sqrt(temp / self.m)
        mean_u = sd * math.sqrt(0.5 * math.pi)
        speed = math.sqrt(float(self.v @ self.v))
        rate = n * L * (speed + mean_u)   # the thinning bound n L (|v| + E|u|)
        wait = 0.0
        while True:
            wait += r.exponential() / rate
            u, s = self._candidate(speed, sd, mean_u)
            w = u - self.v
            if r.uniform() * (speed + s) < math.sqrt(w[0] ** 2 + w[1] ** 2):
                return wait, u

    def next_collision(self):
        """Advance to the end of the next encounter with at least one collision (a contact that is
        not a hop).

        Each entry is the earliest of the arrival processes' next entries, drawn by thinning;
        the time integrals, counters and the needle's state are updated for every entry,
        with contact or not.

        Returns
        -------
        list of tuple
            That encounter's contacts, (t, lam, kind, gout) each.
        """
        r = self.rng
        while True:
            vx, vy = self.v
            wait = u = None
            for n, temp in self.processes:  # each process's next entry, the earlier kept
                if n == 0.0:
                    continue
                w_c, u_c = self._entry(n, temp)
                if wait is None or w_c <= wait:
                    wait, u = w_c, u_c
            self.time += wait
            self.sum_et += 0.5 * (vx * vx + vy * vy) / self.temp * wait
            self.sum_er += 0.5 * self.inertia * self.omega ** 2 / self.temp * wait
            theta = 2.0 * math.pi * r.uniform()
            b = L * (r.uniform() - 0.5)
            self.entries += 1
            v, om, _, contacts = encounter(self.v, self.omega, u, b, theta, restitution=self.alpha,
                                           collapse_speed=self.vc, m=self.m, inertia=self.inertia,
                                           grid=self.grid)
            self.v, self.omega = v, float(om)
            self.theta0 = 2.0 * math.pi * r.uniform()
            kinds = [c[2] for c in contacts]
            self.contacts += len(kinds)
            self.hops += kinds.count("hop")
            ncoll = kinds.count("collision")
            self.collisions += ncoll
            # a recollision: a collision after any earlier contact of the same point
            self.recollisions += ncoll - (1 if kinds and kinds[0] == "collision" else 0)
            self.hits += 1 if contacts else 0
            if ncoll:
                return contacts
