"""Rung 4 of the ladder: event-driven MD of one hard needle among non-interacting
thermalised bath points at density n, the physical system.

It drops the dilute limit of rung 3 (the encounter operator, :mod:`needlebath.dsmc`): at a
finite density the needle meets points it has scattered and cooled, and encounters
overlap. ``explicit_md.run(scene, collisions, ...) -> MDResult`` gives the stationary
temperatures, ``explicit_md.relax(scene, gamma_T0, gamma_R0, times, ...)`` an ensemble
relaxation.
"""

from .plan import DEFAULT_BOX, DEFAULT_COLLAPSE_SPEED, DEFAULT_FAR_BATH, FAR_BATHS, MIN_BOX
from .replica import Replica
from .results import BathProfile, MDResult
from .solver import relax, run

__all__ = ["run", "relax", "MDResult", "BathProfile", "Replica", "DEFAULT_BOX", "DEFAULT_COLLAPSE_SPEED",
           "DEFAULT_FAR_BATH", "FAR_BATHS", "MIN_BOX"]
