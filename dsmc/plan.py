"""What a DSMC run needs from a scene before it starts: the time scales of the Gaussian
energy balance (from :mod:`needlebath.theory`), the start and the burn-in of a replica,
and whether the run is feasible at all."""

from __future__ import annotations

import math

from needlebath.scene import L, M, InputError, Scene

__all__ = ["time_scales", "burn_in_plan", "check_feasible", "BURN_IN_RELAXATION_TIMES",
           "MIN_BURN_IN_COLLISIONS", "MAX_BURN_IN_COLLISIONS", "MAX_TURN_PER_FLIGHT"]

#: Largest burn-in accepted, in collisions per replica (~1 min of one core).
MAX_BURN_IN_COLLISIONS = 10**9
#: Fewest collisions of a default burn-in (per replica).
MIN_BURN_IN_COLLISIONS = 1000
#: Largest mean turn of the needle between two collisions, in radians: beyond it the
#: orientation at a collision is lost to rounding (theta = omega t, relative error 1e-16).
MAX_TURN_PER_FLIGHT = 1e10
#: Burn-in in units of the slowest relaxation time.
BURN_IN_RELAXATION_TIMES = 10.0  # (the start is the stationary Gaussian state: ample)


def time_scales(scene: Scene, gamma_T: float = 1.0, gamma_R: float = 1.0) -> dict:
    """Mean collision frequency and energy loss rates of the Gaussian energy balance at
    (gamma_T, gamma_R), from the theory (:func:`needlebath.theory.collision_rate`,
    :func:`needlebath.theory.energy_balance`), and the rotation time.

    Parameters
    ----------
    scene : Scene
        The scene.
    gamma_T, gamma_R : float
        The needle's temperatures over the bath's at which the rates are taken.

    Returns
    -------
    dict
        ``collision_frequency`` nu = n L sqrt(2/pi) s0 J1 (collisions per unit time), ``nu_T``
        and ``nu_R`` the loss rates of the two energies, ``rotation_time`` sqrt(I/(gamma_R T))
        (the axial velocity only relaxes as the needle turns; inf when gamma_R = 0). Rates per
        absolute reduced time unit (M = L = 1), i.e. per L sqrt(M/T) divided by L sqrt(M/T).
    """
    from needlebath.theory.gaussian import collision_rate
    from needlebath.theory.relaxation import energy_balance

    time_unit = L * math.sqrt(M / scene.temperature)
    _, loss_T, _, loss_R = energy_balance(scene, gamma_T, gamma_R)
    return {
        "collision_frequency": float(collision_rate(scene, gamma_T, gamma_R)) / time_unit,
        "nu_T": float(loss_T) / time_unit,
        "nu_R": float(loss_R) / time_unit,
        "rotation_time": math.sqrt(scene.inertia / (gamma_R * scene.temperature)) if gamma_R > 0 else math.inf,
    }


def burn_in_plan(scene: Scene, operator: str = "contact") -> dict:
    """Default start and burn-in of a replica, from the Gaussian theory.

    With ``operator="encounter"`` the rotation time is not a relaxation time (the
    orientation is uniform at every encounter, so the axial velocity does not wait for the
    needle to turn): the relaxation time is the energy time alone, and the start and rates
    are those of the contact theory (the encounter's own stationary state differs by up to
    tens of per cent at small alpha; ten relaxation times absorb it).

    The start is the Maxwellian at the theory's stationary (gamma_T, gamma_R), so only the
    small non-Gaussian deviation has to relax. The relaxation time is the larger of the
    slowest decay time of the linearised energy balance (1/abs(slowest eigenvalue) of the
    Jacobian of ``theory.relaxation.rates`` at the stationary point; the loss rates alone
    are not decay times: for alpha = 0.9, m/M = 100 the slowest mode is 15 x slower than
    the loss rate of gamma_T) and the rotation time sqrt(I/(gamma_R T)) (the axial velocity
    only relaxes as the needle turns). The burn-in is BURN_IN_RELAXATION_TIMES of it, and
    at least MIN_BURN_IN_COLLISIONS collisions. Where the theory is outside its validated
    range (k > theory.gaussian.K_MAX) the start is the bath temperature and the energy time
    is 10 x the slowest decay time at the bath temperature (cruder; ``source`` says so).

    Parameters
    ----------
    scene : Scene
        The scene.
    operator : {"contact", "encounter"}
        The collision operator the replica runs.

    Returns
    -------
    dict
        ``start`` (gamma_T0, gamma_R0), ``relaxation_time``, ``energy_time``,
        ``rotation_time`` and ``time`` (burn-in), all in absolute time units (M = L = 1), the
        collision frequency ``nu`` there, the estimated burn-in ``collisions`` per replica and
        ``source``.
    """
    from needlebath.theory.gaussian import solve
    from needlebath.theory.relaxation import relaxation_times

    time_unit = math.sqrt(M / scene.temperature) * L
    try:
        st = solve(scene)
        start = (st.gamma_T, st.gamma_R)
        energy = relaxation_times(scene)[0] * time_unit
        source = "theory: slowest eigenvalue of the linearised energy balance"
    except InputError:
        # k > K_MAX: no validated stationary state. The slowest decay time at the bath
        # temperature underestimates the one near the stationary state (by ~8 x at
        # I/(ML^2) = 1e-7..1e-10, M = m, where both can be computed): take 10 x it
        start = (1.0, 1.0)
        sc = time_scales(scene)
        energy = max(1.0 / min(sc["nu_T"], sc["nu_R"]),
                     10.0 * relaxation_times(scene, 1.0, 1.0)[0] * time_unit)
        source = ("10 x the slowest decay time of the linearised energy balance at the bath "
                  "temperature (the theory is outside its validated k range)")
    scales = time_scales(scene, *start)
    rotation = scales["rotation_time"]
    tau = energy if operator == "encounter" else max(energy, rotation)
    nu = scales["collision_frequency"]
    burn = max(BURN_IN_RELAXATION_TIMES * tau, MIN_BURN_IN_COLLISIONS / nu)
    return {"start": start, "relaxation_time": tau, "energy_time": energy, "rotation_time": rotation,
            "time": burn, "nu": nu, "collisions": burn * nu, "source": source}


def check_feasible(scene, plan, burn_time, operator="contact"):
    """InputError when a replica's burn-in would be absurdly long, or (contact operator) the
    needle turns so far between collisions that its orientation is lost to rounding (the
    encounter operator draws a fresh orientation at each encounter).

    Parameters
    ----------
    scene : Scene
        The scene.
    plan : dict
        Its :func:`burn_in_plan` (``nu``, ``rotation_time``, ``energy_time``).
    burn_time : float
        The burn-in time of a replica, in L sqrt(M/T).
    operator : {"contact", "encounter"}
        The collision operator.

    Returns
    -------
    float
        The expected burn-in collisions per replica, burn_time * nu.

    Raises
    ------
    InputError
        Beyond :data:`MAX_TURN_PER_FLIGHT` radians per mean free flight (contact operator), or
        :data:`MAX_BURN_IN_COLLISIONS` burn-in collisions, with the reason in the scene's words.
    """
    nu = plan["nu"]
    turn = 1.0 / (plan["rotation_time"] * nu)  # radians per mean free flight
    if operator == "contact" and not turn <= MAX_TURN_PER_FLIGHT:
        raise InputError(f"density n L^2 = {scene.density:.3g} is too small: the needle turns ~{turn:.2g} rad "
                         f"between collisions (more than {MAX_TURN_PER_FLIGHT:.0e}), so its orientation at "
                         "a collision is lost to rounding")
    coll = burn_time * nu
    if not coll <= MAX_BURN_IN_COLLISIONS:
        if plan["energy_time"] >= plan["rotation_time"] or operator == "encounter":
            if scene.mass_ratio < 1e-2:
                why = (f"a bath point changes the needle's energy by a fraction ~ m/M = "
                       f"{scene.mass_ratio:.3g} per collision")
            elif scene.inertia > 1e2:
                why = f"the needle barely turns (I/(ML^2) = {scene.inertia:.3g})"
            else:
                why = "the slowest energy mode relaxes over that many collisions"
        else:
            why = (f"the axial velocity relaxes only by rotation, one turn per ~{plan['rotation_time'] * nu:.2g} "
                   f"collisions (n L^2 = {scene.density:.3g}, I/(ML^2) = {scene.inertia:.3g})")
        raise InputError(f"burn-in would need {coll:.2g} collisions per replica (limit "
                         f"{MAX_BURN_IN_COLLISIONS:.0e}): {why}")
    return coll

