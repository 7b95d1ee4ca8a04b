"""Run many points through a ``concurrent.futures`` executor, with a resumable results file.

The executor is, in order of preference: one given by the caller; a Dask distributed
cluster (``distributed.Client(address).get_executor()``) when ``scheduler`` names one; a
local ``ProcessPoolExecutor`` when ``workers > 1``; otherwise the calling process itself
(no pool to start for one worker). Every point's seed comes from the root seed and the
point (:func:`validation.runner.point_seed`), so the numbers are the same on any of them.

Each finished point is appended to the results file as one JSON line and flushed at
once; a rerun with the same file skips the points already in it (identified by
:func:`validation.runner.point_key` and the root seed) and tolerates a partial last line
left by an interruption.

Interruption and concurrency: an exception while points run (Ctrl-C, or the SIGTERM the
CLI turns into one) terminates the local pool's workers at once (they also die with the
parent if it is killed outright: ``PR_SET_PDEATHSIG`` on Linux); the points already
appended stay in the file. A results file is written by one process at a time: it is
guarded by ``FILE.lock`` (:func:`output_lock`, an ``fcntl.flock`` that the OS releases when
the holder dies, so a crash cannot leave it stale).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import itertools
import json
import os
import signal
import sys
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from needlebath.scene import InputError, Scene
from needlebath.validation.runner import Point, method_function, point_key, run_point

__all__ = ["grid_points", "run_points", "load_results", "executor", "InlineExecutor", "output_lock"]


class InlineExecutor(cf.Executor):
    """A concurrent.futures Executor that runs each call at submission, in this process."""

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller via the future
            future.set_exception(exc)
        return future


#: Lock files this process holds (path -> open file): re-entrant, closed in pool workers.
_HELD: dict[str, object] = {}


@contextlib.contextmanager
def output_lock(target, what: str | None = None):
    """Hold ``target.lock`` (or ``DIR/.lock`` for a directory) for the duration; one writer only.

    ``fcntl.flock`` with ``LOCK_NB``: a second process asking for the same lock gets a
    one-line :class:`InputError` at once. The OS releases the lock when the holder exits or
    dies, so no stale lock survives a crash (the lock file itself stays, empty of meaning).
    Re-entrant within one process.
    """
    target = Path(target)
    lock_path = target / ".lock" if target.is_dir() else target.with_name(target.name + ".lock")
    key = str(lock_path.resolve())
    if key in _HELD:
        yield lock_path
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        yield lock_path
        return
    try:
        fh = open(lock_path, "a+", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot create the lock file {lock_path}: {exc.strerror or exc}") from None
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.seek(0)
        holder = fh.read().strip()
        fh.close()
        raise InputError(f"{what or target} is being written by another needlebath process"
                         f"{f' (pid {holder})' if holder.isdigit() else ''}; wait for it to finish "
                         f"or choose another output (lock: {lock_path})") from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    _HELD[key] = fh
    try:
        yield lock_path
    finally:
        _HELD.pop(key, None)
        fh.close()  # releases the lock (forked children closed their copies at start)


def _worker_init(parent: int):
    """Pool worker set-up: die with the parent, leave Ctrl-C and SIGTERM to the parent."""
    for fh in list(_HELD.values()):  # copies inherited through fork; the parent's lock stays
        with contextlib.suppress(Exception):
            fh.close()
    _HELD.clear()
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the terminal sends Ctrl-C to the whole group
    signal.signal(signal.SIGTERM, signal.SIG_DFL)   # the parent's handler raises; a worker just ends
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
            if os.getppid() != parent:  # the parent died before the call
                os._exit(1)


def _kill_workers(ex) -> None:
    """Terminate a ProcessPoolExecutor's workers now (cancelled points are recomputed later)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None, *, timeout: float = 30.0):
    """An executor for :func:`run_points` (context manager; shut down on exit).

    Parameters
    ----------
    workers : int
        Local worker processes (ignored with ``scheduler``); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.1:8786``.
    timeout : float
        Seconds to wait for the scheduler to answer.
    """
    if scheduler:
        try:
            import distributed
        except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
            raise InputError(f"--scheduler needs dask.distributed: {exc}") from None
        try:
            client = distributed.Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the dask scheduler at {scheduler}: "
                             f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
        ex = client.get_executor()
        try:
            yield ex
        except BaseException:
            ex.shutdown(wait=False)  # cancel what is left (e.g. on Ctrl-C), do not wait for it
            raise
        else:
            ex.shutdown(wait=True)
        finally:
            client.close()
    elif workers > 1:
        ex = cf.ProcessPoolExecutor(max_workers=workers, initializer=_worker_init,
                                    initargs=(os.getpid(),))
        try:
            yield ex
        except BaseException:
            _kill_workers(ex)  # no worker outlives an interruption, none finishes a cancelled point
            raise
        else:
            ex.shutdown(wait=True)
    else:
        yield InlineExecutor()


def grid_points(method: str, *, alpha: Iterable[float], mass_ratio: Iterable[float] = (1.0,),
                inertia: Iterable[float] = (1.0 / 12,), density: Iterable[float] = (1.0,),
                task: str = "steady", **options) -> list[Point]:
    """The outer product of the scene grids as points (alpha varies fastest last).

    Every scene is validated here, so a bad value fails before anything runs.
    """
    points = []
    for a, m, i, n in itertools.product(np.atleast_1d(alpha), np.atleast_1d(mass_ratio),
                                        np.atleast_1d(inertia), np.atleast_1d(density)):
        scene = Scene(restitution=float(a), mass_ratio=float(m), inertia=float(i), density=float(n))
        points.append(Point.make(method, scene, task=task, **options))
    if not points:
        raise InputError("the grid is empty")
    return points


def _identity(key: str, root_seed: int) -> str:
    return f"{root_seed}|{key}"


def load_results(path) -> dict[str, dict]:
    """Records of a results file, keyed by point identity; repairs a partial last line.

    A last line cut short by an interruption is dropped (and cut from the file, so that
    appending continues on a fresh line); any other unreadable line is an InputError.
    """
    path = Path(path)
    if not path.exists():
        return {}
    if path.is_dir():
        raise InputError(f"results file {path} is a directory")
    data = path.read_bytes()
    done: dict[str, dict] = {}
    good_end = 0
    pos = 0
    number = 0
    while pos < len(data):
        nl = data.find(b"\n", pos)
        if nl == -1:
            break  # no newline: a line cut short by an interruption
        number += 1
        raw = data[pos:nl]
        last = not data[nl + 1:].strip()
        if raw.strip():
            try:
                rec = json.loads(raw)
                if not isinstance(rec, dict) or "point" not in rec or "root_seed" not in rec:
                    raise ValueError("not a sweep record")
            except ValueError:
                if last:
                    break  # a damaged last line: drop it, the point is recomputed
                raise InputError(f"results file {path}, line {number}: not a sweep record") from None
            done[_identity(rec["point"], rec["root_seed"])] = rec
        pos = good_end = nl + 1
    if good_end < len(data):
        with open(path, "r+b") as fh:
            fh.truncate(good_end)
    return done


def _report(progress, done: int, total: int) -> None:
    if progress is None:
        return
    if hasattr(progress, "points"):  # needlebath.cli.progress.Progress: counts points
        progress.points(done, total)
    else:
        progress(done / total if total else 1.0)


def run_points(points: list[Point], seed: int, *, workers: int = 1, scheduler: str | None = None,
               results: str | os.PathLike | None = None, progress: Callable[[float], None] | None = None,
               pool: cf.Executor | None = None, on_record: Callable[[dict], None] | None = None,
               accept: Callable[[dict], bool] | None = None) -> list[dict]:
    """Compute ``points`` and return their records in the order given.

    Parameters
    ----------
    points : list of Point
    seed : int
        Root seed; each point's seed is derived from it and the point.
    workers, scheduler :
        See :func:`executor` (ignored when ``pool`` is given).
    results : path, optional
        JSON Lines file: points already in it are not recomputed, new ones are appended
        (and flushed) as they finish. Held under :func:`output_lock` while the points run.
    progress : callable, optional
        Called with the fraction of points done; an object with a ``points(done, total)``
        method (:class:`needlebath.cli.progress.Progress`) is given counts instead.
    pool : Executor, optional
        Use this executor instead of making one.
    on_record : callable, optional
        Called with each new record as it arrives.
    accept : callable, optional
        A record read back from ``results`` is reused only if ``accept(record)`` is true
        (e.g. only records of this needlebath version); the others are recomputed.

    An exception while the points run (KeyboardInterrupt included) stops the remaining
    points (a local pool's workers are terminated) and propagates; the records already
    appended to ``results`` are kept.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    keys = [point_key(p) for p in points]
    lock = output_lock(results, what=f"the results file {results}") if results is not None \
        else contextlib.nullcontext()
    with lock:
        done = load_results(results) if results is not None else {}
        if accept is not None:
            done = {k: r for k, r in done.items() if accept(r)}
        todo: dict[str, Point] = {}
        for key, p in zip(keys, points):
            ident = _identity(key, seed)
            if ident not in done and ident not in todo:
                todo[ident] = p
        functions = {ident: method_function(p) for ident, p in todo.items()}
        total = len(set(_identity(k, seed) for k in keys))
        finished = total - len(todo)
        _report(progress, finished, total)
        try:
            sink = open(results, "a", encoding="utf-8") if results is not None else None
        except OSError as exc:
            raise InputError(f"cannot write the results file {results}: {exc.strerror or exc}") from None

        def keep(ident, rec):
            nonlocal finished
            done[ident] = rec
            if sink is not None:
                sink.write(json.dumps(rec, allow_nan=False) + "\n")
                sink.flush()
            if on_record:
                on_record(rec)
            finished += 1
            _report(progress, finished, total)

        try:
            if todo and pool is None and scheduler is None and workers <= 1:
                for ident, p in todo.items():  # in this process, one after the other
                    keep(ident, run_point(p, seed, functions[ident]))
            elif todo:
                ctx = contextlib.nullcontext(pool) if pool is not None else executor(workers, scheduler)
                with ctx as ex:
                    futures = {ex.submit(run_point, p, seed, functions[ident]): ident
                               for ident, p in todo.items()}
                    for future in cf.as_completed(futures):
                        keep(futures[future], future.result())
        finally:
            if sink is not None:
                sink.close()
    return [done[_identity(k, seed)] for k in keys]
