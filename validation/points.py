"""What to compute: points, their keys and seeds, and the adapters that compute them.

A :class:`Point` names one computation (method, task, scene, method options); its
:func:`point_key` is a canonical string that identifies it in a results file, and
:func:`point_seed` derives its seed from the root seed and that key alone, so a point gets
the same numbers whatever executor, worker or order runs it. :func:`rung` places a point on
the ladder of methods (``theory``, ``dsmc`` with the contact operator, ``encounter``, ``md``),
or on the fed encounter rung (``fed``: the encounter operator fed the arrivals an MD point
measured, between ``encounter`` and ``md``).

The adapters call the packages' public functions (``theory.solve``, ``dsmc.run``,
``explicit_md.run`` and the ``relax`` functions) and return the record of
:func:`needlebath.result.record` (the relaxations: their ``to_dict()``).
:func:`validation.executors.run_point` adds ``status``, ``point`` (the key), ``root_seed``
and, for a failure, ``failure`` and ``message``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from typing import Callable, Iterable

import numpy as np

from needlebath.scene import InputError, Scene

__all__ = ["Point", "point_key", "point_seed", "rung", "grid_points", "register_method", "method_function",
           "METHODS", "TASKS", "RUNGS", "ARRIVAL_FIELDS"]

#: Methods the sweep knows, and the tasks each can do.
METHODS = ("theory", "dsmc", "md")
TASKS = ("steady", "relax")
#: The ladder of methods, from the paper's theory to the physical system.
RUNGS = ("theory", "dsmc", "encounter", "md")
#: The order of a point's ``arrivals`` option (the fields of needlebath.dsmc.Arrivals).
ARRIVAL_FIELDS = ("flux", "fresh_temperature", "returning_temperature", "returning_fraction")

#: Method options a point may carry (everything else is refused).
OPTION_NAMES = frozenset({"collisions", "replicas", "rate", "operator", "collapse_speed", "histograms", "box",
                          "walls", "gamma_T0", "gamma_R0", "times", "time_limit", "repeat", "arrivals",
                          "returns"})


@dataclasses.dataclass(frozen=True)
class Point:
    """One computation of a sweep or a validation scene.

    Parameters
    ----------
    method : str
        ``theory``, ``dsmc``, ``md`` (or a name registered with :func:`register_method`).
    scene : Scene
        The physical scene.
    options : tuple
        Sorted ``(name, value)`` pairs of method options: ``collisions`` (total over
        replicas), ``replicas``, ``rate`` (dsmc: ``exact`` or the paper's approximation),
        ``operator`` (dsmc: ``contact``, the paper's equation and the default, which a key
        leaves out, or ``encounter``, its dilute limit), ``collapse_speed`` (v_c of the
        collapse regularisation in sqrt(T/M), for the encounter operator and the md; a key
        leaves it out when it is not given: the method's default),
        ``histograms``, ``box``/``walls`` (md); ``returns`` (md: False for the overlap-only MD,
        whose points are forgotten when they leave the needle's disk; a key leaves it out
        when it is not given); ``arrivals`` (the encounter operator fed an
        MD's arrivals: a tuple in the order of :data:`ARRIVAL_FIELDS`); for ``task="relax"``: ``gamma_T0``,
        ``gamma_R0`` and ``times`` (a tuple, in units of L sqrt(M/T)); ``time_limit`` (CPU
        seconds of the point's own process, which is killed after them); ``repeat`` (an index that only changes the
        point's seed, for independent repetitions).
    task : str
        ``steady`` (stationary temperatures) or ``relax`` (temperatures against time).
    """

    method: str
    scene: Scene
    options: tuple = ()
    task: str = "steady"

    @classmethod
    def make(cls, method: str, scene: Scene, task: str = "steady", **options) -> "Point":
        """A point with its options cleaned into the canonical form of :attr:`options`.

        Options given as None, and ``operator="contact"`` (the default operator), are left out, so
        that such a point keeps the key and the seed it has without them; sequences become tuples
        of float and numpy scalars Python numbers.

        Parameters
        ----------
        method : str
            ``theory``, ``dsmc``, ``md`` (or a name registered with :func:`register_method`).
        scene : Scene
            The physical scene.
        task : str
            ``steady`` or ``relax`` (:data:`TASKS`).
        **options
            Method options, names from the options of :class:`Point` (``collisions``,
            ``replicas``, ``rate``, ...).

        Returns
        -------
        Point
            The point, its options sorted by name.

        Raises
        ------
        InputError
            For an unknown task or option name.
        """
        if task not in TASKS:
            raise InputError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
        bad = set(options) - OPTION_NAMES
        if bad:
            raise InputError(f"unknown method option(s): {', '.join(sorted(bad))}")
        clean = {}
        for name, value in options.items():
            if value is None or (name == "operator" and value == "contact"):
                continue  # the default operator keeps the keys (and seeds) points always had
            if isinstance(value, (list, tuple, np.ndarray)):
                value = tuple(float(v) for v in value)
            elif isinstance(value, np.generic):
                value = value.item()
            clean[name] = value
        return cls(method, scene, tuple(sorted(clean.items())), task)

    @property
    def opts(self) -> dict:
        """The method options as a dict, name -> value."""
        return dict(self.options)

    def describe(self) -> str:
        """Short human label, e.g. ``dsmc alpha=0.9 m/M=1 I=0.0833 nL2=1``.

        Returns
        -------
        str
            The method (with ``/relax`` for a relaxation), the scene, and those of the options
            ``rate``, ``walls``, ``operator``, ``collapse_speed``, ``arrivals``, ``returns`` that
            differ from ``exact``, ``thermal`` and ``contact``.
        """
        s = self.scene
        extra = {k: v for k, v in self.options if k in ("rate", "walls", "operator", "collapse_speed", "arrivals",
                                                        "returns")
                 and v not in ("exact", "thermal", "contact")}
        tail = "".join(f" {k}={v}" for k, v in extra.items())
        return (f"{self.method}{'/relax' if self.task == 'relax' else ''} alpha={s.restitution:g} "
                f"m/M={s.mass_ratio:g} I={s.inertia:.4g} nL2={s.density:g}{tail}")


def _canonical(x):
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float):
        return float(repr(x))  # round-trips exactly
    if isinstance(x, (tuple, list)):
        return [_canonical(v) for v in x]
    if isinstance(x, dict):
        return {k: _canonical(v) for k, v in sorted(x.items())}
    return x


def point_key(point: Point) -> str:
    """Canonical identity of a point (scene + method + task + options), as a JSON string.

    Parameters
    ----------
    point : Point
        The point.

    Returns
    -------
    str
        Compact JSON with sorted keys, floats written so that they round-trip exactly.
    """
    body = {"method": point.method, "task": point.task, "scene": point.scene.to_dict(),
            "options": dict(point.options)}
    return json.dumps(_canonical(body), sort_keys=True, separators=(",", ":"))


def point_seed(root_seed: int, point: Point) -> int:
    """The point's seed: ``SeedSequence([root_seed, digest of point_key])``, 32 bits.

    It depends on the root seed and the point only, never on the scheduling order, the
    executor or the number of workers.

    Parameters
    ----------
    root_seed : int
        The sweep's root seed.
    point : Point
        The point; its :func:`point_key` enters through the first 16 bytes of its SHA-256.

    Returns
    -------
    int
        A seed in [0, 2^32).
    """
    digest = hashlib.sha256(point_key(point).encode()).digest()
    words = np.frombuffer(digest[:16], dtype="<u4").tolist()
    seq = np.random.SeedSequence([int(root_seed), *words])
    return int(seq.generate_state(1, np.uint32)[0])


def rung(point: Point) -> str:
    """The ladder rung a point belongs to.

    Parameters
    ----------
    point : Point
        The point.

    Returns
    -------
    str
        ``theory``, ``dsmc`` (contact), ``encounter``, ``md``, ``fed`` (the encounter operator
        with ``arrivals``) or ``overlap`` (the overlap-only MD, ``returns=False``); for a
        registered method, its name.
    """
    if point.method == "dsmc" and point.opts.get("operator") == "encounter":
        return "fed" if point.opts.get("arrivals") is not None else "encounter"
    if point.method == "md" and point.opts.get("returns") is False:
        return "overlap"
    return point.method


def grid_points(method: str, *, alpha: Iterable[float], mass_ratio: Iterable[float] = (1.0,),
                inertia: Iterable[float] = (1.0 / 12,), density: Iterable[float] = (1.0,),
                task: str = "steady", **options) -> list[Point]:
    """The outer product of the scene grids as points (alpha varies fastest last).

    Every scene is validated here, so a bad value fails before anything runs.

    Parameters
    ----------
    method : str
        The method of every point.
    alpha : iterable of float
        Restitution coefficients alpha of the needle-point collisions.
    mass_ratio : iterable of float
        Mass ratios m/M of a bath point to the needle.
    inertia : iterable of float
        The needle's moments of inertia I in units of M L^2 (1/12: a uniform rod).
    density : iterable of float
        Bath densities n L^2.
    task : str
        ``steady`` or ``relax``.
    **options
        Method options of every point (:meth:`Point.make`).

    Returns
    -------
    list of Point
        One point per scene, in the order alpha, mass ratio, inertia, density (the last
        varying fastest).

    Raises
    ------
    InputError
        For an invalid scene, option or task, or an empty grid.
    """
    points = []
    for a, m, i, n in itertools.product(np.atleast_1d(alpha), np.atleast_1d(mass_ratio),
                                        np.atleast_1d(inertia), np.atleast_1d(density)):
        scene = Scene(restitution=float(a), mass_ratio=float(m), inertia=float(i), density=float(n))
        points.append(Point.make(method, scene, task=task, **options))
    if not points:
        raise InputError("the grid is empty")
    return points


# --- adapters: (scene, seed, **options) -> record ------------------------------------------

def _given(**options) -> dict:
    """The options that were given (None: the method's own default)."""
    return {k: v for k, v in options.items() if v is not None}


def _theory_steady(scene, seed, **_):
    from needlebath import theory
    return theory.solve(scene).to_dict()


def _dsmc_steady(scene, seed, collisions=10**5, replicas=4, rate="exact", operator="contact",
                 histograms=False, collapse_speed=None, arrivals=None, **_):
    from needlebath import dsmc
    if arrivals is not None:
        if len(arrivals) != len(ARRIVAL_FIELDS):
            raise InputError(f"arrivals must be {len(ARRIVAL_FIELDS)} numbers ({', '.join(ARRIVAL_FIELDS)}), "
                             f"got {arrivals!r}")
        arrivals = dict(zip(ARRIVAL_FIELDS, arrivals))
    res = dsmc.run(scene, int(collisions), replicas=int(replicas), seed=seed, workers=1, rate=rate,
                   operator=operator, histograms=bool(histograms),
                   **_given(collapse_speed=collapse_speed, arrivals=arrivals))
    return res.to_dict()


def _md_steady(scene, seed, collisions=10**4, replicas=4, box=None, walls="thermal", histograms=False,
               collapse_speed=None, returns=None, **_):
    from needlebath import explicit_md
    res = explicit_md.run(scene, int(collisions), replicas=int(replicas), seed=seed, workers=1, walls=walls,
                          histograms=bool(histograms),
                          **_given(box=box, collapse_speed=collapse_speed, returns=returns))
    return res.to_dict()


def _relax_record(relaxation, **parameters) -> dict:
    """A relaxation's own record (scene, cost, seed, version, provenance) with the point's
    other options among its parameters."""
    rec = relaxation.to_dict()
    rec["parameters"].update(parameters)
    return rec


def _theory_relax(scene, seed, gamma_T0, gamma_R0, times, **opts):
    from needlebath import theory
    return _relax_record(theory.relax(scene, gamma_T0, gamma_R0, np.asarray(times, dtype=float)), **opts)


def _ensemble_relax(relax, scene, seed, gamma_T0, gamma_R0, times, replicas, opts, **method_options):
    """The DSMC's and the MD's ensembles."""
    return _relax_record(relax(scene, gamma_T0, gamma_R0, np.asarray(times, dtype=float), replicas=int(replicas),
                               seed=seed, workers=1, **method_options), **opts)


def _dsmc_relax(scene, seed, gamma_T0, gamma_R0, times, replicas=None, rate=None, operator="contact",
                collapse_speed=None, **opts):
    from needlebath import dsmc
    return _ensemble_relax(dsmc.relax, scene, seed, gamma_T0, gamma_R0, times, replicas, opts, operator=operator,
                           **_given(rate=rate, collapse_speed=collapse_speed))


def _md_relax(scene, seed, gamma_T0, gamma_R0, times, replicas=None, box=None, walls=None, collapse_speed=None,
              **opts):
    from needlebath import explicit_md
    return _ensemble_relax(explicit_md.relax, scene, seed, gamma_T0, gamma_R0, times, replicas, opts,
                           **_given(box=box, walls=walls, collapse_speed=collapse_speed))


_ADAPTERS: dict[tuple[str, str], Callable] = {
    ("theory", "steady"): _theory_steady,
    ("dsmc", "steady"): _dsmc_steady,
    ("md", "steady"): _md_steady,
    ("theory", "relax"): _theory_relax,
    ("dsmc", "relax"): _dsmc_relax,
    ("md", "relax"): _md_relax,
}


def register_method(name: str, function: Callable, task: str = "steady") -> None:
    """Register ``function(scene, seed, **options) -> record dict`` as method ``name``.

    Used by tests to drive the sweep machinery with a tiny stochastic stand-in. The
    function must be importable by reference (a module-level function) to run in a
    process pool or on a dask cluster.

    Parameters
    ----------
    name : str
        The method's name, as a point's ``method``.
    function : callable
        ``function(scene, seed, **options)`` returning a record dict.
    task : str
        The task it computes (``steady`` or ``relax``).
    """
    _ADAPTERS[(name, task)] = function


def method_function(point: Point) -> Callable:
    """The adapter that computes ``point``.

    Parameters
    ----------
    point : Point
        The point.

    Returns
    -------
    callable
        ``function(scene, seed, **options) -> record dict`` for the point's method and task.

    Raises
    ------
    InputError
        For an unknown method/task.
    """
    try:
        return _ADAPTERS[(point.method, point.task)]
    except KeyError:
        raise InputError(f"no method {point.method!r} with task {point.task!r}; "
                         f"known: {', '.join(sorted({m for m, _ in _ADAPTERS}))}") from None


