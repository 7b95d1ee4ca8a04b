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

import importlib.util as _importlib_util

from needlebath.result import VERSION, Cost, Estimate, Provenance
from needlebath.scene import InputError, Scene

__version__ = VERSION

__all__ = ["Scene", "InputError", "Estimate", "Cost", "Provenance", "VERSION", "predict"]


def predict(scene, tolerance=0.01, **options):
    """gamma_T, gamma_R of a scene within a relative tolerance, from the cheapest source good enough.

    A thin entry to :func:`needlebath.validation.predict.predict`, imported inside the call so
    that the package root imports no rung (the one exception of ``tests/test_layout.py``).

    Parameters
    ----------
    scene : Scene
        The scene (reduced units, T = 1).
    tolerance : float or str
        Relative tolerance tau on both gammas, 1 sigma (``0.01`` or ``"1%"``).
    **options
        ``max_cpu``, ``plan``, ``seed``, ``workers``, ``atlas``, ``density_law``, ``work_precision``:
        as for :func:`needlebath.validation.predict.predict`.

    Returns
    -------
    needlebath.validation.predict.Prediction
        The frozen answer: values with total error bars, source, error budget, the theory's
        distance, cost and provenance.
    """
    from needlebath.validation.predict import predict as _predict
    return _predict(scene, tolerance, **options)

# The method packages (theory/, dsmc/, ...) stand beside this folder in a source checkout and
# are mapped under needlebath by installation alone (pyproject.toml's package-dir). Imported as
# the bare folder (``python -m needlebath`` or ``python -c 'import needlebath'`` run in the
# checkout's root, whose folder then shadows the installed package), it would be half a
# package: say so at once instead of failing later on a missing subpackage.
if _importlib_util.find_spec("needlebath.theory") is None:
    raise ImportError(
        f"needlebath was imported from {__path__[0]}, a source checkout's folder that holds only the "  # noqa: F821
        "package root; its method packages are mapped in at installation. Install it (pip install . "
        "or pip install -e .) and run from outside the checkout's root, or use the `needlebath` command.")
