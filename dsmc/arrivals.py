"""The fed encounter rung: the encounter operator fed the arrivals the MD measured.

Between the encounter limit (rung 3: every point that enters the needle's disk comes from
the equilibrium bath at T) and the MD at density n (rung 4) lies one question: how much of
MD − encounter is the *changed bath* the needle meets (entries of points that are slower
or faster than the equilibrium flux's, some of them returning after an earlier contact),
and how much the rest (encounters that overlap, correlations between the needle and the
points that return)? The fed rung answers the first: each encounter is still a two-body
encounter with a point that is then forgotten, but the points enter as the MD measured.

The fed bath is the superposition of two independent arrival processes, each the
equilibrium entry flux of a Maxwellian bath (isotropic, ``needlebath._arrivals``):

* fresh points (never touched the needle) at T_f = T x ``fresh_temperature``,
* returning points (touched it before) at T_r = T x ``returning_temperature``,

with densities n_c chosen so that, for a needle at rest, their entry rates are
(1 − f) x flux and f x flux times the equilibrium rate n L E|u| (f =
``returning_fraction``, flux = ``flux``). A flux-Maxwellian at T_c enters at the rate
n_c L sd_c sqrt(pi/2), sd_c = sqrt(T_c/m), so

    n_f = n (1 − f) flux / sqrt(T_f/T),    n_r = n f flux / sqrt(T_r/T).

The mean kinetic energy of the points that enter from a flux-Maxwellian at T_c, over that
of the equilibrium flux, is T_c/T: the temperature ratios are the MD's
``arrival_temperature_fresh`` and ``arrival_temperature_returning`` as measured. Away from
V = 0 each rate follows its own n_c L E_c|u − V|, so the V-dependence of the total rate,
which the time average weighs the needle's states by, is that of the two baths.

What the rung does not carry: the angular and speed distribution of the entries beyond
their mean energy, any correlation of an entry with the needle's state (a returning point
comes back to the needle that cooled it), and overlapping encounters; they stay in
MD − fed (the *remainder*).

A constant factor on both rates (``flux``) only rescales the clock: every dwell time of the
needle is divided by it, so the time averages do not change (tests/test_encounter.py).
The gammas depend on the temperatures and f alone, and are homogeneous of degree one in
(T_f, T_r): gamma(c T_f, c T_r, f) = c gamma(T_f, T_r, f) (the encounter limit scales with
the bath temperature; time is rescaled by sqrt(c)).
"""

from __future__ import annotations

import dataclasses
import math

from needlebath.scene import InputError, check_number

__all__ = ["Arrivals", "MD_FIELDS", "from_record", "input_error"]

#: The MD record's fields that feed the rung, by :class:`Arrivals` field.
MD_FIELDS = {"flux": "arrival_flux", "fresh_temperature": "arrival_temperature_fresh",
             "returning_temperature": "arrival_temperature_returning", "returning_fraction": "returning_fraction"}


@dataclasses.dataclass(frozen=True)
class Arrivals:
    """The points entering the needle's disk, as a superposition of two equilibrium fluxes.

    Parameters
    ----------
    flux : float
        Entries per unit time of a needle at rest over the equilibrium rate n L E|u| (> 0;
        only sets the clock).
    fresh_temperature : float
        T_f / T of the points that never touched the needle (> 0).
    returning_temperature : float
        T_r / T of the points that touched it before (> 0).
    returning_fraction : float
        f, the share of the entries by returning points, in [0, 1].

    ``Arrivals()`` is the equilibrium bath: the fed rung is then the plain encounter limit
    (bit for bit: with f = 0 the returning process is not drawn).
    """

    flux: float = 1.0
    fresh_temperature: float = 1.0
    returning_temperature: float = 1.0
    returning_fraction: float = 0.0

    def __post_init__(self):
        checked = {
            "flux": check_number("arrivals flux", self.flux, low=0.0),
            "fresh_temperature": check_number("arrivals fresh_temperature", self.fresh_temperature, low=0.0),
            "returning_temperature": check_number("arrivals returning_temperature", self.returning_temperature,
                                                  low=0.0),
            "returning_fraction": check_number("arrivals returning_fraction", self.returning_fraction, low=0.0,
                                               high=1.0, low_open=False, high_open=False),
        }
        for key, value in checked.items():
            object.__setattr__(self, key, value)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d) -> "Arrivals":
        """From a dict of the fields (the record's ``arrivals``); unknown keys are an InputError."""
        if isinstance(d, Arrivals):
            return d
        if not isinstance(d, dict):
            raise InputError(f"arrivals must be a needlebath.dsmc.Arrivals or a dict of its fields, got {d!r}")
        extra = set(d) - {f.name for f in dataclasses.fields(cls)}
        if extra:
            raise InputError(f"unknown arrivals field(s): {', '.join(sorted(extra))}")
        return cls(**d)

    def kernel_rates(self):
        """(n_f/n, sqrt(T_f/T), n_r/n, sqrt(T_r/T)): each process's density over the bath's and
        thermal-speed factor (module docstring); n_r = 0 when f = 0, n_f = 0 when f = 1."""
        f = self.returning_fraction
        s_f, s_r = math.sqrt(self.fresh_temperature), math.sqrt(self.returning_temperature)
        return (1.0 - f) * self.flux / s_f, s_f, f * self.flux / s_r, s_r

    @property
    def mean_temperature(self) -> float:
        """T_eff / T = (1 − f) T_f/T + f T_r/T, the entries' mean temperature ratio at V = 0."""
        f = self.returning_fraction
        return (1.0 - f) * self.fresh_temperature + f * self.returning_temperature


def from_record(rec) -> Arrivals | None:
    """The arrivals an MD record measured (its ``arrival_flux``, ``arrival_temperature_fresh``,
    ``arrival_temperature_returning``, ``returning_fraction``), or None when it lacks any of them
    (or holds a value outside their ranges). A returning temperature is irrelevant without
    returning points: with f = 0 it is taken as 1 when the record has none."""
    if not rec:
        return None
    values = {name: rec.get(key) for name, key in MD_FIELDS.items()}
    if values["returning_fraction"] == 0.0 and values["returning_temperature"] is None:
        values["returning_temperature"] = 1.0
    if any(v is None for v in values.values()):
        return None
    try:
        return Arrivals(**values)
    except InputError:
        return None


def input_error(rec, arrivals: Arrivals, gamma: float) -> float:
    """The error a fed gamma inherits from the MD's statistical errors of its inputs.

    First order in the errors, with the sensitivity of the model gamma = g0 T_eff/T,
    T_eff = (1 − f) T_f + f T_r (:attr:`Arrivals.mean_temperature`). Its part along a
    common temperature shift is exact (gamma is homogeneous of degree one in T_f, T_r);
    the weights of T_r and f, f and (T_r − T_f), are the first-order model (measured in
    tests/test_encounter.py). The inputs' errors are taken as independent (the MD reports
    no covariance); the flux does not enter (it only sets the clock).

    Parameters
    ----------
    rec : dict
        The MD record, with ``arrival_temperature_fresh_err``,
        ``arrival_temperature_returning_err`` and ``returning_fraction_err`` (a missing one
        counts as 0).
    arrivals : Arrivals
        The inputs the fed rung ran at.
    gamma : float
        The fed rung's gamma_T or gamma_R.
    """
    a = arrivals
    f = a.returning_fraction
    err = {name: float(rec.get(f"{MD_FIELDS[name]}_err") or 0.0)
           for name in ("fresh_temperature", "returning_temperature", "returning_fraction")}
    rel = math.sqrt(((1.0 - f) * err["fresh_temperature"]) ** 2 + (f * err["returning_temperature"]) ** 2
                    + ((a.returning_temperature - a.fresh_temperature) * err["returning_fraction"]) ** 2)
    return abs(gamma) * rel / a.mean_temperature
