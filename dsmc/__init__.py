"""Exact DSMC of the homogeneous Boltzmann equation for one needle in a thermal point bath.

Only the needle is simulated; the bath enters through its Maxwellian flux. The collision
rate depends on the needle's orientation, which turns during free flights, so collision
times are drawn by thinning (Lewis-Shedler) against a bound constant over the flight.
``rate="frozen"`` keeps the paper's approximation (Viot & Talbot 2004, Sec. Simulation)
for comparison. See :func:`run` and :func:`relax`.

Two collision operators, two rungs of the validation ladder (issue 9):
``operator="contact"`` (default, rung 2) is the paper's Boltzmann equation, one contact
with a fresh thermal point per collision; ``operator="encounter"`` (rung 3,
:mod:`needlebath.dsmc.encounter`) is its exact dilute limit, the whole two-body encounter
with a point entering the needle's disk, recollisions, chatter and sliding included. The
explicit MD at density n (rung 4) differs from rung 3 only by many-body effects.

Example::

    >>> from needlebath import dsmc
    >>> from needlebath import Scene
    >>> r = dsmc.run(Scene(0.5), 10**7, replicas=4, seed=1, workers=None)
    >>> r.gamma_T, r.gamma_R                      # Estimate(value, error), time averages
    >>> r.autocorrelation_time["gamma_T"]         # tau in L sqrt(M/T) and in collisions
    >>> dsmc.relax(Scene(0.5, density=0.05), 2.0, 0.3, [0, 10, 20], replicas=2000)  # + cost, seed
    >>> e = dsmc.run(Scene(0.5), 10**6, replicas=8, operator="encounter")  # the dilute limit
    >>> e.gamma_R, e.recollision_fraction, e.overlap_density

Notes on the physics measured with it (see the tests): n L^2 sets the number of collisions
per rotation of the needle (nu sqrt(I/T) ~ 0.3 n L^2 at I = 1/12, M = m), so in the DSMC
the density is not only a time scale, as it is in the Gaussian theory: the theta-averaged
rate of eq 9 assumes an isotropic orientation at each collision, and at large n L^2 the
axial velocity relaxes only as the needle turns (correlation times in collisions grow
~ n, relaxation from an isotropic start lags the isotropic-Gaussian theory). The measured
shifts of the exact stationary gammas between n = 0.01, 1 and 100 are below ~0.1-0.2 %
(within error bars of 1e-4 at n <= 1 and 2e-3 at n = 100). The frozen-rate scheme is
biased by +13 % (n = 0.01) to -6 % (n = 100) in gamma_T at alpha = 0.5, M = m.
"""

from needlebath.dsmc.solver import (OPERATORS, RATES, AutocorrelationTime, DSMCRelaxation, DSMCResult,
                                    EncounterResult, burn_in_plan, relax, run, time_scales)

__all__ = ["run", "relax", "DSMCResult", "EncounterResult", "DSMCRelaxation", "AutocorrelationTime", "RATES",
           "OPERATORS", "time_scales", "burn_in_plan"]
