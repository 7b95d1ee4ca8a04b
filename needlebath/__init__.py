"""needlebath: the temperatures of an inelastic needle in a thermal point bath, by a ladder
of methods that each drop one approximation of the rung before.

The package root is the ground floor every method stands on: the scene
(:mod:`needlebath.scene`), the result protocol (:mod:`needlebath.result`), the statistics
(:mod:`needlebath.stats`), the replica map (:mod:`needlebath.parallel`), the input limits
(:mod:`needlebath.limits`), the random generator and the needle-point contact shared by the
kernels (``_rng``, ``_contact``) and the plain references of the tests
(:mod:`needlebath.reference`). The methods are subpackages, the rungs of a ladder:

- :mod:`needlebath.theory`: Enskog-Boltzmann theory with a Gaussian ansatz (Viot & Talbot
  2004, eqs 14-17);
- :mod:`needlebath.dsmc`: exact DSMC of the kinetic equation, with the paper's
  single-contact collision operator or the two-body encounter operator (its dilute limit);
- :mod:`needlebath.explicit_md`: event-driven MD of a hard needle in an explicit bath;
- :mod:`needlebath.validation`: reports, sweeps and regression checks;
- :mod:`needlebath.cli`: the command line.

Example::

    >>> from needlebath import Scene, theory
    >>> theory.solve(Scene(0.5)).gamma_T
"""

from __future__ import annotations

import os as _os

from needlebath.result import VERSION, Cost, Estimate, Provenance
from needlebath.scene import InputError, Scene

__version__ = VERSION

__all__ = ["Scene", "InputError", "Estimate", "Cost", "Provenance", "VERSION"]

# In a source checkout the method folders (theory/, dsmc/, ...) stand beside this folder,
# not inside it (the installed wheel maps them under needlebath through package-dir). Let
# ``python -m pytest`` or ``python -m needlebath`` run from the checkout's root find them.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if (not _os.path.isdir(_os.path.join(_os.path.dirname(__file__), "theory"))
        and _os.path.isfile(_os.path.join(_root, "pyproject.toml"))
        and _os.path.isfile(_os.path.join(_root, "theory", "__init__.py"))):
    __path__.append(_root)  # noqa: F821 - a package's __path__
