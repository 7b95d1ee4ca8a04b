"""Exact DSMC of the homogeneous Boltzmann equation for one needle in a thermal point bath.

Only the needle is simulated; the bath enters through its Maxwellian flux. The collision
rate depends on the needle's orientation, which turns during free flights, so collision
times are drawn by thinning (Lewis-Shedler) against a bound constant over the flight.
``rate="frozen"`` keeps the paper's approximation (Viot & Talbot 2004, Sec. Simulation)
for comparison. See :func:`run` and :func:`relax`.

Example::

    >>> import dsmc
    >>> from theory.scene import Scene
    >>> r = dsmc.run(Scene(0.5), 10**7, replicas=4, seed=1, workers=None)
    >>> r.gamma_T, r.gamma_R                      # Estimate(value, error), time averages
    >>> r.autocorrelation_time["gamma_T"]         # tau in L sqrt(M/T) and in collisions
    >>> dsmc.relax(Scene(0.5, density=0.05), 2.0, 0.3, [0, 10, 20], replicas=2000)

Notes on the physics measured with it (see the tests): the exact stationary gammas agree
between n = 0.01, 1 and 100 within their error bars (1e-4 at n <= 1, 2e-3 at n = 100), but at large density the axial
velocity relaxes only as the needle turns, so correlation times in collisions grow ~ n and
relaxation from an isotropic start lags the isotropic-Gaussian theory; the frozen-rate
scheme is biased by +13 % (n = 0.01) to -6 % (n = 100) in gamma_T at alpha = 0.5, M = m.
"""

from dsmc.solver import RATES, AutocorrelationTime, DSMCResult, relax, run, time_scales

__all__ = ["run", "relax", "DSMCResult", "AutocorrelationTime", "RATES", "time_scales"]
