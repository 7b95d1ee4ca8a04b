"""The scene: the physical description shared by every method.

Reduced units throughout: needle mass M = 1, needle length L = 1, Boltzmann constant
k_B = 1. A scene fixes the restitution, the bath-to-needle mass ratio, the needle's
moment of inertia, the bath density and the bath temperature. Each method takes only
what it needs: the theory ignores the density (its orientation-averaged Boltzmann
equation, eq 9, has the density only as a time scale), the DSMC uses it for the collision
rate (where n L^2 also fixes the number of collisions per turn of the needle), the MD for
the bath.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["InputError", "Scene", "check_number", "k_of", "M", "L"]

#: Needle mass, length (reduced units).
M = 1.0
L = 1.0


def k_of(mass_ratio, inertia):
    """The paper's k = L^2 / (4 I (1/m + 1/M)) (after eq 15), vectorised; the one
    definition of k (the theory's integrals depend on the scene through it alone).

    Written as L^2 m M / (4 I (m + M)) so that it has no 1/m overflow for tiny m.

    Parameters
    ----------
    mass_ratio : array_like
        m/M > 0, the bath point mass over the needle mass.
    inertia : array_like
        I/(M L^2) > 0, the needle's moment of inertia.

    Returns
    -------
    numpy.ndarray or float
        k, dimensionless, broadcast over the inputs.
    """
    m = np.asarray(mass_ratio, dtype=float)
    return L * L * m * M / (4.0 * np.asarray(inertia, dtype=float) * (m + M))


class InputError(ValueError):
    """Bad input from a user: the message is one readable line naming what is wrong."""


def check_number(name, value, *, low=None, high=None, low_open=True, high_open=True, unit=""):
    """Return ``value`` as a float, or raise :class:`InputError` naming ``name``.

    Rejects NaN, infinities, non-numbers and values outside the interval given by
    ``low``/``high`` (open or closed ends as flagged).

    Parameters
    ----------
    name : str
        What the number is, for the message.
    value : float
        The number given.
    low, high : float, optional
        Ends of the allowed interval (None: unbounded).
    low_open, high_open : bool
        Whether each end is excluded.
    unit : str
        The unit, named in the message.

    Returns
    -------
    float
        ``value`` as a float.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    rng = f"{lo}{'-inf' if low is None else format(low, 'g')}, {'inf' if high is None else format(high, 'g')}{hi}"
    what = f"{name}{' (' + unit + ')' if unit else ''}"
    if not math.isfinite(x):
        raise InputError(f"{what} must be a finite number in {rng}, got {value!r}")
    if low is not None and (x < low or (low_open and x == low)):
        raise InputError(f"{what} must be in {rng}, got {x:g}")
    if high is not None and (x > high or (high_open and x == high)):
        raise InputError(f"{what} must be in {rng}, got {x:g}")
    return x


@dataclass(frozen=True)
class Scene:
    """One needle in a thermal bath of point particles (reduced units M = L = k_B = 1).

    Parameters
    ----------
    restitution : float
        Normal restitution coefficient alpha of needle-point collisions, 0 <= alpha <= 1.
    mass_ratio : float
        Bath point mass over needle mass, m/M, in (0, inf).
    inertia : float
        Needle moment of inertia I/(M L^2), in (0, inf); 1/12 for a homogeneous needle,
        1/16 for one with a heavy centre.
    density : float
        Bath number density n L^2 (points per needle length squared), in (0, inf).
        In the orientation-averaged Boltzmann equation (eq 9) it only sets the time
        scale; in the DSMC, which follows the orientation, it also sets the number of
        collisions per turn (measured shifts of the stationary gammas stay below
        ~0.2 %); in the MD it sets how far the bath is from the dilute limit.
    temperature : float
        Bath temperature T (k_B = 1), in (0, inf). The temperature ratios gamma_T and
        gamma_R do not depend on it; it sets the velocity scale.
    """

    restitution: float
    mass_ratio: float = 1.0
    inertia: float = 1.0 / 12.0
    density: float = 1.0
    temperature: float = 1.0

    def __post_init__(self):
        # frozen: validated values are written through object.__setattr__
        checked = {
            "restitution": check_number("restitution alpha", self.restitution, low=0.0, high=1.0,
                                        low_open=False, high_open=False),
            "mass_ratio": check_number("mass ratio m/M", self.mass_ratio, low=0.0),
            "inertia": check_number("inertia I/(M L^2)", self.inertia, low=0.0),
            "density": check_number("density n L^2", self.density, low=0.0),
            "temperature": check_number("temperature T", self.temperature, low=0.0),
        }
        for key, value in checked.items():
            object.__setattr__(self, key, value)

    # --- names from the physics -------------------------------------------------------
    @property
    def alpha(self) -> float:
        """Normal restitution coefficient (alias of ``restitution``)."""
        return self.restitution

    @property
    def k(self) -> float:
        """The paper's k = L^2 / (4 I (1/m + 1/M)) (dimensionless, :func:`k_of`)."""
        return float(k_of(self.mass_ratio, self.inertia))

    def to_dict(self) -> dict:
        """Plain dict of the scene's fields (JSON-ready).

        Returns
        -------
        dict
            restitution, mass_ratio, inertia, density, temperature.
        """
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Scene":
        """Inverse of :meth:`to_dict`; unknown keys are an :class:`InputError`.

        Parameters
        ----------
        d : dict
            Scene fields by name (as :meth:`to_dict` writes them; missing ones take defaults).

        Returns
        -------
        Scene
            The scene.
        """
        allowed = {"restitution", "mass_ratio", "inertia", "density", "temperature"}
        extra = set(d) - allowed
        if extra:
            raise InputError(f"unknown scene field(s): {', '.join(sorted(extra))}")
        return cls(**d)
