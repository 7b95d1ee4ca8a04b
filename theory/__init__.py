"""Rung 1 of the ladder: the Enskog-Boltzmann theory of a needle in a thermal point bath
with a Gaussian ansatz (Viot & Talbot, PRE 69, 2004, eqs 14-17).

It solves the paper's Boltzmann equation (single-contact collision operator) under one
approximation, the Gaussian velocity distribution; the exact DSMC (rung 2) drops it.

Public API: ``solve(scene)``, ``solve_grid(restitution, mass_ratio, inertia)``,
``relax(scene, gamma_T0, gamma_R0, times)``, ``collision_frequency(scene, gamma_T,
gamma_R)``, ``relaxation_times(scene, ...)``, ``energy_balance(scene, gamma_T, gamma_R)``
(the gain and loss rates of the energy balance), ``k_of(mass_ratio, inertia)``, and
``theory.integrals.integrals(a, k)`` (J1, I1..I4). The solver modules pull in numba
(the compiled scalar kernels of ``solve`` and ``solve_grid``) and scipy.integrate (~0.4 s),
so they are imported on first use (PEP 562) and ``import needlebath.theory`` (hence
``needlebath --help``) stays fast. The scene and
result types live at the package root (``from needlebath import Scene``).
"""


#: Lazily imported public names -> defining module.
_LAZY = {
    "solve": "needlebath.theory.gaussian",
    "solve_grid": "needlebath.theory.gaussian",
    "TheoryResult": "needlebath.theory.gaussian",
    "collision_frequency": "needlebath.theory.gaussian",
    "relax": "needlebath.theory.relaxation",
    "relaxation_times": "needlebath.theory.relaxation",
    "energy_balance": "needlebath.theory.relaxation",
    "k_of": "needlebath.theory.gaussian",
    # the integrals live in theory.integrals (a package attribute of the same name would
    # be shadowed by the submodule once it is imported): from needlebath.theory.integrals import integrals
}

__all__ = [*_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'needlebath.theory' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
