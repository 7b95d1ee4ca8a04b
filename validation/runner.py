"""Method adapters and per-point seeds: one grid point in, one flat JSON record out.

A :class:`Point` names what to compute (method, task, scene, method options); its
:func:`point_key` is a canonical string that identifies it in a results file, and
:func:`point_seed` derives its seed from the root seed and that key alone, so a point gets
the same numbers whatever executor, worker or order runs it.

The adapters call the packages' public functions (``theory.solve``, ``dsmc.run``,
``explicit_md.run`` and the ``relax`` functions) and return the record of
:func:`needlebath.result.record` plus ``status``, ``point`` (the key), ``root_seed`` and,
unless ``status`` is ``"ok"``, ``failure`` (a category) and ``message``.

``record["status"]`` is one of:

- ``"ok"``: finite gamma_T, gamma_R;
- ``"failed"``: a physical failure, data for the stability maps (``failure``: ``stall``,
  ``collapse``, ``no root``, or ``slow`` when the point's ``time_limit`` ran out), see
  :func:`classify_failure`;
- ``"error"``: a Python exception that is none of those, or a non-finite temperature: a
  bug in our code (``failure`` is ``"error"``). ``validate``, ``sweep`` and ``regress``
  exit non-zero and list such points.

A method that raises does not stop a sweep: its failure or error is a result (bad input,
an :class:`InputError`, does stop it, in one line; so does KeyboardInterrupt).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import math
import time
from typing import Callable

import numpy as np

from needlebath.scene import InputError, Scene

__all__ = ["Point", "point_key", "point_seed", "run_point", "register_method", "method_function",
           "available", "classify_failure", "METHODS", "TASKS", "STATUSES"]

#: Methods the sweep knows, and the tasks each can do.
METHODS = ("theory", "dsmc", "md")
TASKS = ("steady", "relax")
#: Values of record["status"]: a result, a physical failure (data), an error (a bug).
STATUSES = ("ok", "failed", "error")

#: Method options a point may carry (everything else is refused).
OPTION_NAMES = frozenset({"collisions", "replicas", "rate", "operator", "histograms", "box", "walls",
                          "gamma_T0", "gamma_R0", "times", "time_limit", "repeat"})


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
        leaves out, or ``encounter``, its dilute limit),
        ``histograms``, ``box``/``walls`` (md); for ``task="relax"``: ``gamma_T0``,
        ``gamma_R0`` and ``times`` (a tuple, in units of L sqrt(M/T)); ``time_limit`` (wall
        seconds, the point is killed after it); ``repeat`` (an index that only changes the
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
        return dict(self.options)

    def describe(self) -> str:
        """Short human label, e.g. ``dsmc alpha=0.9 m/M=1 I=0.0833 n=1``."""
        s = self.scene
        extra = {k: v for k, v in self.options if k in ("rate", "walls", "operator")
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
    """Canonical identity of a point (scene + method + task + options), as a JSON string."""
    body = {"method": point.method, "task": point.task, "scene": point.scene.to_dict(),
            "options": dict(point.options)}
    return json.dumps(_canonical(body), sort_keys=True, separators=(",", ":"))


def point_seed(root_seed: int, point: Point) -> int:
    """The point's seed: ``SeedSequence([root_seed, digest of point_key])``, 32 bits.

    It depends on the root seed and the point only, never on the scheduling order, the
    executor or the number of workers.
    """
    digest = hashlib.sha256(point_key(point).encode()).digest()
    words = np.frombuffer(digest[:16], dtype="<u4").tolist()
    seq = np.random.SeedSequence([int(root_seed), *words])
    return int(seq.generate_state(1, np.uint32)[0])


# --- adapters ---------------------------------------------------------------------------

def _theory_steady(scene, seed, **opts):
    from needlebath import theory
    t0 = time.perf_counter(), time.process_time()
    res = theory.solve(scene)
    wall, cpu = time.perf_counter() - t0[0], time.process_time() - t0[1]
    rec = res.to_dict()
    # the theory's own cost record may be empty; the sweep measures it
    if not rec.get("wall_seconds"):
        rec["wall_seconds"] = wall
    if not rec.get("cpu_seconds"):
        rec["cpu_seconds"] = cpu
    return rec


def _dsmc_steady(scene, seed, collisions=10**5, replicas=4, rate="exact", operator="contact",
                 histograms=False, **_):
    from needlebath import dsmc
    res = dsmc.run(scene, int(collisions), replicas=int(replicas), seed=seed, workers=1,
                   rate=rate, operator=operator, histograms=bool(histograms))
    rec = res.to_dict()
    if histograms and "histograms" not in rec and getattr(res, "histograms", None) is not None:
        from needlebath.result import jsonable
        rec["histograms"] = jsonable(res.histograms)
    return rec


def _md_steady(scene, seed, collisions=10**4, replicas=4, box=None, walls="thermal",
               histograms=False, **_):
    from needlebath import explicit_md
    kwargs = dict(replicas=int(replicas), seed=seed, workers=1, walls=walls, histograms=bool(histograms))
    if box is not None:
        kwargs["box"] = box
    res = explicit_md.run(scene, int(collisions), **kwargs)
    rec = res.to_dict()
    if histograms and "histograms" not in rec and getattr(res, "histograms", None) is not None:
        from needlebath.result import jsonable
        rec["histograms"] = jsonable(res.histograms)
    return rec


def _relaxation_record(method, scene, seed, relaxation, wall, cpu, **opts):
    from needlebath.result import jsonable
    out = {"method": method, "task": "relax", "scene": scene.to_dict(), "seed": seed,
           "times": relaxation.times, "gamma_T": relaxation.gamma_T, "gamma_R": relaxation.gamma_R,
           "gamma_T_err": relaxation.gamma_T_err, "gamma_R_err": relaxation.gamma_R_err,
           "wall_seconds": wall, "cpu_seconds": cpu, "parameters": opts}
    from needlebath.result import VERSION
    out["version"] = VERSION
    return jsonable(out)


def _relax(module_name, scene, seed, gamma_T0, gamma_R0, times, replicas=None, operator="contact", **opts):
    module = importlib.import_module(f"needlebath.{module_name}")
    t0, c0 = time.perf_counter(), time.process_time()
    times = np.asarray(times, dtype=float)
    if module_name == "theory":
        rel = module.relax(scene, gamma_T0, gamma_R0, times)
        seed = None
    else:  # the ensembles' own record (EnsembleRelaxation.to_dict): cost, seed, provenance
        extra = {"operator": operator} if module_name == "dsmc" else {}
        rel = module.relax(scene, gamma_T0, gamma_R0, times, replicas=int(replicas), seed=seed, workers=1, **extra)
        rec = rel.to_dict()
        rec["parameters"].update(opts)
        return rec
    return _relaxation_record("theory", scene, seed, rel, time.perf_counter() - t0, time.process_time() - c0,
                              gamma_T0=gamma_T0, gamma_R0=gamma_R0, replicas=replicas, **opts)


def _theory_relax(scene, seed, **o):
    return _relax("theory", scene, seed, **o)


def _dsmc_relax(scene, seed, **o):
    return _relax("dsmc", scene, seed, **o)


def _md_relax(scene, seed, **o):
    return _relax("explicit_md", scene, seed, **o)


_ADAPTERS: dict[tuple[str, str], Callable] = {
    ("theory", "steady"): _theory_steady,
    ("dsmc", "steady"): _dsmc_steady,
    ("md", "steady"): _md_steady,
    ("theory", "relax"): _theory_relax,
    ("dsmc", "relax"): _dsmc_relax,
    ("md", "relax"): _md_relax,
}

_MODULES = {"theory": ("needlebath.theory", "solve", "relax"), "dsmc": ("needlebath.dsmc", "run", "relax"),
            "md": ("needlebath.explicit_md", "run", "relax")}


def register_method(name: str, function: Callable, task: str = "steady") -> None:
    """Register ``function(scene, seed, **options) -> record dict`` as method ``name``.

    Used by tests to drive the sweep machinery with a tiny stochastic stand-in. The
    function must be importable by reference (a module-level function) to run in a
    process pool or on a dask cluster.
    """
    _ADAPTERS[(name, task)] = function
    _REGISTERED.add((name, task))


_REGISTERED: set = set()


def method_function(point: Point) -> Callable:
    """The adapter that computes ``point`` (InputError for an unknown method/task)."""
    try:
        return _ADAPTERS[(point.method, point.task)]
    except KeyError:
        raise InputError(f"no method {point.method!r} with task {point.task!r}; "
                         f"known: {', '.join(sorted({m for m, _ in _ADAPTERS}))}") from None


def available(method: str, task: str = "steady") -> tuple[bool, str]:
    """Whether a built-in method's package exposes its entry point yet, and why not."""
    if (method, task) in _REGISTERED:
        return True, "registered"
    if method not in _MODULES:
        return ((method, task) in _ADAPTERS, "registered" if (method, task) in _ADAPTERS else "unknown method")
    module_name, steady, relax = _MODULES[method]
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # a package under construction may not import
        return False, f"`import {module_name}` fails: {type(exc).__name__}: {exc}"
    attr = steady if task == "steady" else relax
    if not hasattr(module, attr):
        return False, f"`{module_name}.{attr}` does not exist yet"
    return True, "ok"


def classify_failure(exc: BaseException) -> str:
    """Category of a failed point for the stability maps: stall, collapse, no root, slow or error.

    Every category but ``"error"`` is a physical failure (record status ``"failed"``);
    ``"error"`` is anything else (status ``"error"``).
    """
    if isinstance(exc, TimeLimitExceeded):
        return "slow"
    text = f"{type(exc).__name__} {exc}".lower()
    if "stall" in text or "budget exceeded" in text or "timeout" in text or "too many" in text:
        return "stall"
    if "collapse" in text:
        return "collapse"
    if "root" in text or "converge" in text or "bracket" in text:
        return "no root"
    return "error"


class TimeLimitExceeded(RuntimeError):
    """A point did not finish within its ``time_limit`` (category ``slow``)."""


def _with_time_limit(function, limit, *args, **kwargs):
    """Run ``function`` in a forked child; kill it after ``limit`` wall seconds.

    A compiled kernel cannot be interrupted from Python, so the only safe way to bound a
    point's time is a process of its own. The child inherits the compiled kernels.
    """
    import os
    import pickle
    import select
    import signal

    if not hasattr(os, "fork"):  # pragma: no cover - not on Linux/macOS: no limit
        return function(*args, **kwargs)
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_fd)
        signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C and SIGTERM are the parent's to handle;
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # it kills this child on its way out
        try:
            try:
                payload = pickle.dumps(("ok", function(*args, **kwargs)))
            except BaseException as exc:  # noqa: BLE001 - sent to the parent
                kind = "input" if isinstance(exc, InputError) else "error"
                payload = pickle.dumps((kind, (type(exc).__name__, str(exc))))
            with os.fdopen(write_fd, "wb") as fh:
                fh.write(payload)
        finally:
            os._exit(0)
    os.close(write_fd)
    chunks, deadline = [], time.monotonic() + limit
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                os.kill(pid, signal.SIGKILL)
                raise TimeLimitExceeded(f"time limit exceeded: not finished after {limit:g} s (killed)")
            ready, _, _ = select.select([read_fd], [], [], left)
            if ready:
                data = os.read(read_fd, 1 << 20)
                if not data:
                    break
                chunks.append(data)
    finally:
        os.close(read_fd)
        if os.waitpid(pid, os.WNOHANG) == (0, 0):  # still running (interrupted, or timed out)
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
    if not chunks:
        raise RuntimeError("the point's process died without a result")
    status, value = pickle.loads(b"".join(chunks))
    if status == "input":
        raise InputError(value[1])
    if status == "error":
        raise RuntimeError(f"{value[0]}: {value[1]}")
    return value


def run_point(point: Point, root_seed: int, function: Callable | None = None) -> dict:
    """Compute one point and return its flat record (never raises for a method failure).

    Parameters
    ----------
    point : Point
    root_seed : int
        Root seed of the sweep; the point's own seed is :func:`point_seed`.
    function : callable, optional
        The adapter (looked up from the registry when None). Passing it explicitly lets
        a registered stand-in run in a worker process that never registered it.
    """
    function = function or method_function(point)
    seed = point_seed(root_seed, point)
    key = point_key(point)
    opts = point.opts
    limit = opts.pop("time_limit", None)
    opts.pop("repeat", None)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        if limit is None:
            rec = dict(function(point.scene, seed, **opts))
        else:
            rec = dict(_with_time_limit(function, float(limit), point.scene, seed, **opts))
        rec.setdefault("status", "ok")
        for name in ("gamma_T", "gamma_R"):
            value = rec.get(name)
            if point.task == "steady" and (value is None or not math.isfinite(float(value))):
                rec["status"] = "error"  # a method that returns no number without raising: a bug
                rec["failure"] = "error"
                rec["message"] = f"{name} is not a finite number"
    except InputError:
        raise  # bad input for this point (a count, an option): the user's to fix, one line
    except Exception as exc:  # a method failure is a result of the sweep, not a crash
        category = classify_failure(exc)
        rec = {"method": point.method, "task": point.task, "scene": point.scene.to_dict(),
               "seed": seed, "status": "error" if category == "error" else "failed", "failure": category,
               "message": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:300],
               "gamma_T": None, "gamma_T_err": None, "gamma_R": None, "gamma_R_err": None,
               "wall_seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
               "parameters": point.opts}
        from needlebath.result import VERSION, jsonable
        rec["version"] = VERSION
        rec = jsonable(rec)
    rec.setdefault("task", point.task)
    rec["point"] = key
    rec["root_seed"] = int(root_seed)
    rec["options"] = _canonical(point.opts)
    return rec
