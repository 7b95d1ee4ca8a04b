"""Enskog-Boltzmann theory of a needle in a thermal point bath with a Gaussian ansatz
(Viot & Talbot, PRE 69, 2004, eqs 14-17), and the shared scene and result types.

Public API: ``solve(scene)``, ``solve_grid(restitution, mass_ratio, inertia)``,
``relax(scene, gamma_T0, gamma_R0, times)``, ``collision_frequency(scene, gamma_T,
gamma_R)``, ``relaxation_times(scene, ...)``, the shared types, and
``theory.integrals.integrals(a, k)`` (J1, I1..I4). The solver modules pull in
scipy.optimize / scipy.integrate (~0.4 s), so they are imported on first use (PEP 562)
and ``import theory`` (hence ``needlebath --help``) stays fast.
"""

from theory.result import VERSION, Cost, Estimate, Provenance
from theory.scene import InputError, Scene

__version__ = VERSION

#: Lazily imported public names -> defining module.
_LAZY = {
    "solve": "theory.gaussian",
    "solve_grid": "theory.gaussian",
    "TheoryResult": "theory.gaussian",
    "collision_frequency": "theory.gaussian",
    "relax": "theory.relaxation",
    "relaxation_times": "theory.relaxation",
    # the integrals live in theory.integrals (a package attribute of the same name would
    # be shadowed by the submodule once it is imported): from theory.integrals import integrals
}

__all__ = ["Scene", "InputError", "Estimate", "Cost", "Provenance", "VERSION", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'theory' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
