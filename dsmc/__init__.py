"""Rungs 2 and 3 of the ladder: exact DSMC of the homogeneous kinetic equation of one needle
in a thermal point bath, with either collision operator.

Only the needle is simulated; the bath enters through its Maxwellian flux.

- ``operator="contact"`` (default, rung 2, :mod:`needlebath.dsmc.contact`): the paper's
  Boltzmann equation, one contact with a fresh thermal point per collision, solved exactly.
  It drops the Gaussian ansatz of the theory (rung 1). The collision rate depends on the
  needle's orientation, which turns during free flights, so collision times are drawn by
  thinning (Lewis-Shedler) against a bound constant over the flight; ``rate="frozen"``
  keeps the paper's approximation (Viot & Talbot 2004, Sec. Simulation) for comparison.
- ``operator="encounter"`` (rung 3, :mod:`needlebath.dsmc.encounter`): its exact dilute
  limit, the whole two-body encounter with a point entering the needle's disk,
  recollisions, chatter and sliding included. It drops the single-contact collision; the
  explicit MD at density n (rung 4) drops the dilute limit in turn. Fed the arrivals an MD
  measured (``arrivals=Arrivals(...)``, :mod:`needlebath.dsmc.arrivals`) it is the *fed*
  encounter rung, which splits MD − encounter into the changed bath and the rest.

Modules: :mod:`~needlebath.dsmc.solver` (the public :func:`run` and :func:`relax`),
:mod:`~needlebath.dsmc.results`, :mod:`~needlebath.dsmc.plan` (time scales and burn-in from
the theory), :mod:`~needlebath.dsmc.replica` (one replica's run), and the kernels.

Example::

    >>> from needlebath import Scene, dsmc
    >>> r = dsmc.run(Scene(0.5), 10**7, replicas=4, seed=1, workers=None)
    >>> r.gamma_T, r.gamma_R                      # Estimate(value, error), time averages
    >>> r.autocorrelation_time["gamma_T"]         # tau in L sqrt(M/T) and in collisions
    >>> dsmc.relax(Scene(0.5, density=0.05), 2.0, 0.3, [0, 10, 20], replicas=2000)  # + cost, seed
    >>> e = dsmc.run(Scene(0.5), 10**6, replicas=8, operator="encounter")  # the dilute limit
    >>> e.gamma_R, e.recollision_fraction, e.overlap_density
"""

from needlebath.dsmc.arrivals import Arrivals
from needlebath.dsmc.plan import burn_in_plan, time_scales
from needlebath.dsmc.results import AutocorrelationTime, DSMCRelaxation, DSMCResult, EncounterResult
from needlebath.dsmc.solver import OPERATORS, RATES, relax, run

__all__ = ["run", "relax", "Arrivals", "DSMCResult", "EncounterResult", "DSMCRelaxation", "AutocorrelationTime", "RATES",
           "OPERATORS", "time_scales", "burn_in_plan"]
