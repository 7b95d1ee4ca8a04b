"""Event-driven MD of one hard needle among non-interacting thermalised bath points.

The cross-check of the Boltzmann assumption (PHYSICS.md, "Explicit event-driven MD"):
``explicit_md.run(scene, collisions, ...) -> MDResult`` (stationary temperatures) and
``explicit_md.relax(scene, gamma_T0, gamma_R0, times, ...) -> Relaxation`` (ensemble).
"""

from .md import (DEFAULT_BOX, DEFAULT_COLLAPSE_SPEED, DEFAULT_FAR_BATH, BathProfile, MDResult, Replica,
                 relax, run)

__all__ = ["run", "relax", "MDResult", "BathProfile", "Replica", "DEFAULT_BOX", "DEFAULT_COLLAPSE_SPEED",
           "DEFAULT_FAR_BATH"]
