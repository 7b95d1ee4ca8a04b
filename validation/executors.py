"""How points are computed: executors, time limits, output locks and resumable results files.

:func:`run_point` computes one point in this process (or, with a ``time_limit``, in a forked
child that is killed once it has used that many CPU seconds) and returns its record; a method failure is a
record, never an exception. ``record["status"]`` is one of :data:`STATUSES`:

- ``"ok"``: finite gamma_T, gamma_R;
- ``"failed"``: a physical failure, data for the stability maps (``failure``: ``stall``,
  ``collapse``, ``no root``, or ``slow`` when the point's ``time_limit`` ran out), see
  :func:`classify_failure`;
- ``"error"``: a Python exception that is none of those, or a non-finite temperature: a
  bug in our code (``failure`` is ``"error"``). ``validate``, ``sweep`` and ``regress``
  exit non-zero and list such points.

Bad input (an :class:`InputError`) does stop a sweep, in one line; so does KeyboardInterrupt.

:func:`run_points` runs many points through a ``concurrent.futures`` executor: one given by
the caller; a Dask distributed cluster (``distributed.Client(address).get_executor()``) when
``scheduler`` names one; a local ``ProcessPoolExecutor`` when ``workers > 1``; otherwise the
calling process itself. Every point's seed comes from the root seed and the point
(:func:`validation.points.point_seed`), so the numbers are the same on any of them.

Each finished point is appended to the results file as one JSON line and flushed at
once; a rerun with the same file skips the points already in it (identified by
:func:`validation.points.point_key` and the root seed) and tolerates a partial last line
left by an interruption.

Interruption and concurrency: an exception while points run (Ctrl-C, or the SIGTERM the
CLI turns into one) kills the local pool's workers at once (they also die with the
parent if it is killed outright: ``PR_SET_PDEATHSIG`` on Linux); the points already
appended stay in the file. A results file is written by one process at a time: it is
guarded by ``FILE.lock`` (:func:`output_lock`, an ``fcntl.flock`` that the OS releases when
the holder dies, so a crash cannot leave it stale; the holder removes the file on release).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import math
import os
import signal
import sys
import time
from pathlib import Path
from typing import Callable


from needlebath.limits import check_seed
from needlebath.scene import InputError
from needlebath.validation.points import Point, _canonical, method_function, point_key, point_seed

__all__ = ["run_point", "run_points", "load_results", "executor", "InlineExecutor", "output_lock",
           "classify_failure", "die_with_parent", "TimeLimitExceeded", "STATUSES"]

#: Values of record["status"]: a result, a physical failure (data), an error (a bug).
STATUSES = ("ok", "failed", "error")


class InlineExecutor(cf.Executor):
    """A concurrent.futures Executor that runs each call at submission, in this process."""

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` now and hand back its outcome as a finished future.

        Parameters
        ----------
        fn : callable
            The call to run.
        *args, **kwargs
            Its arguments.

        Returns
        -------
        concurrent.futures.Future
            Done: holding ``fn``'s value, or the exception it raised.
        """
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
    dies, so no stale lock survives a crash (a crash leaves the empty file, which the next
    holder takes over); the holder removes the file when it releases the lock. A file that
    was removed while this process waited on it is not the lock any more: it is opened again.
    Re-entrant within one process. A context manager; the lock file holds the holder's pid.

    Parameters
    ----------
    target : str or os.PathLike
        The file or directory about to be written.
    what : str, optional
        How the error message names the output (default: ``target``).

    Yields
    ------
    pathlib.Path
        The lock file's path (no lock is taken where ``fcntl`` is missing).

    Raises
    ------
    InputError
        When another process holds the lock, or the lock file cannot be created.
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
    while True:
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
        try:
            same = os.path.samestat(os.fstat(fh.fileno()), os.stat(lock_path))
        except OSError:  # removed by the holder that released it
            same = False
        if same:
            break
        fh.close()  # the previous holder's file, already removed: take the new one
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    _HELD[key] = fh
    try:
        yield lock_path
    finally:
        _HELD.pop(key, None)
        with contextlib.suppress(OSError):
            os.unlink(lock_path)  # while still locked: nobody can take the file being removed
        fh.close()  # releases the lock (forked children closed their copies at start)


def die_with_parent(parent: int) -> None:
    """In a forked child: be killed (SIGKILL) when the process ``parent`` ends (Linux).

    A child that outlives its parent also holds the parent's inherited pipes open, among
    them a pool worker's sentinel, on which the pool's owner waits for that worker to end.
    Elsewhere than on Linux it does nothing.

    Parameters
    ----------
    parent : int
        The parent's process id; when the parent has already ended, the child exits at once.
    """
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
            if os.getppid() != parent:  # the parent died before the call
                os._exit(1)


def _worker_init(parent: int):
    """Pool worker set-up: die with the parent, leave Ctrl-C and SIGTERM to the parent."""
    for fh in list(_HELD.values()):  # copies inherited through fork; the parent's lock stays
        with contextlib.suppress(Exception):
            fh.close()
    _HELD.clear()
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the terminal sends Ctrl-C to the whole group
    signal.signal(signal.SIGTERM, signal.SIG_DFL)   # the parent's handler raises; a worker just ends
    die_with_parent(parent)


#: The local pools now running (for :func:`kill_live_pools`).
_LIVE_POOLS: set = set()


def kill_live_pools() -> None:
    """SIGKILL the workers of every local pool now running (the CLI's last resort when an
    interrupted command has not ended within its grace time)."""
    for ex in list(_LIVE_POOLS):
        for proc in _pool_processes(ex):
            with contextlib.suppress(Exception):
                proc.kill()


def _pool_processes(ex) -> list:
    """The worker processes of a ProcessPoolExecutor (its private ``_processes``)."""
    return list((getattr(ex, "_processes", None) or {}).values())


def _kill_workers(ex) -> None:
    """Terminate a ProcessPoolExecutor's workers now (cancelled points are recomputed later)."""
    procs = _pool_processes(ex)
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

    On an exception in the ``with`` block (Ctrl-C included) the points left are cancelled: a
    local pool's workers are killed, a Dask executor is shut down without waiting.

    Parameters
    ----------
    workers : int
        Local worker processes (ignored with ``scheduler``); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.1:8786``.
    timeout : float
        Seconds to wait for the scheduler to answer.

    Yields
    ------
    concurrent.futures.Executor
        A Dask client's executor, a process pool of ``workers`` processes, or an executor
        that runs each task in this process.

    Raises
    ------
    InputError
        When the scheduler cannot be reached.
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
        _LIVE_POOLS.add(ex)
        try:
            yield ex
        except BaseException:
            _kill_workers(ex)  # no worker outlives an interruption, none finishes a cancelled point
            raise
        else:
            ex.shutdown(wait=True)
        finally:
            _LIVE_POOLS.discard(ex)
    else:
        yield InlineExecutor()


def _identity(key: str, root_seed: int) -> str:
    return f"{root_seed}|{key}"


def load_results(path) -> dict[str, dict]:
    """Records of a results file, keyed by point identity; repairs a partial last line.

    A last line cut short by an interruption is dropped (and cut from the file, so that
    appending continues on a fresh line); any other unreadable line is an InputError.

    Parameters
    ----------
    path : str or os.PathLike
        A JSON Lines results file of :func:`run_points`.

    Returns
    -------
    dict
        Identity (the point's key with the root seed) -> record; empty when the file does
        not exist. A point recorded twice keeps its last record.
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

    An exception while the points run (KeyboardInterrupt included) stops the remaining
    points (a local pool's workers are terminated) and propagates; the records already
    appended to ``results`` are kept.

    Parameters
    ----------
    points : list of Point
        The points; a point given twice is computed once.
    seed : int
        Root seed; each point's seed is derived from it and the point.
    workers : int
        Local worker processes, see :func:`executor` (ignored when ``pool`` is given).
    scheduler : str, optional
        Address of a Dask scheduler, see :func:`executor` (ignored when ``pool`` is given).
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

    Returns
    -------
    list of dict
        One record (:func:`run_point`) per point, in the order of ``points``.
    """
    seed = check_seed(seed)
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


def classify_failure(exc: BaseException) -> str:
    """Category of a failed point for the stability maps: stall, collapse, no root, slow or error.

    Every category but ``"error"`` is a physical failure (record status ``"failed"``);
    ``"error"`` is anything else (status ``"error"``).

    Parameters
    ----------
    exc : BaseException
        The exception the method raised.

    Returns
    -------
    str
        ``"slow"`` for :class:`TimeLimitExceeded`; otherwise read from the exception's type
        and message: ``"stall"`` (stall, budget exceeded, timeout, too many), ``"collapse"``,
        ``"no root"`` (root, converge, bracket), or ``"error"``.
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


#: A time-limited point's child is also ended after this many times its limit in wall seconds.
WALL_GUARD = 10.0


def _with_time_limit(function, limit, *args, **kwargs):
    """Run ``function`` in a forked child that is killed once it has used ``limit`` CPU seconds.

    A compiled kernel cannot be interrupted from Python, so the only safe way to bound a
    point's time is a process of its own (it inherits the compiled kernels). The bound is
    the child's own CPU time (``RLIMIT_CPU``, whole seconds, rounded up), so whether a point
    is ``slow`` does not depend on how busy the machine is; a wall-clock guard of
    :data:`WALL_GUARD` times the limit (plus a minute) ends a child that gets no CPU at all.
    """
    import math
    import os
    import pickle
    import resource
    import select
    import signal

    if not hasattr(os, "fork"):  # pragma: no cover - not on Linux/macOS: no limit
        return function(*args, **kwargs)
    cpu_limit = max(1, math.ceil(limit))
    read_fd, write_fd = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_fd)
        signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C and SIGTERM are the parent's to handle;
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # it kills this child on its way out,
        die_with_parent(parent)                        # and a killed parent takes it along
        try:
            resource.setrlimit(resource.RLIMIT_CPU, (cpu_limit, cpu_limit))  # SIGKILL at the limit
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
    chunks, deadline = [], time.monotonic() + WALL_GUARD * limit + 60.0
    status = None
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            ready, _, _ = select.select([read_fd], [], [], left)
            if ready:
                data = os.read(read_fd, 1 << 20)
                if not data:
                    break
                chunks.append(data)
    finally:
        os.close(read_fd)
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done == 0:  # still running (interrupted, or past the guard)
            os.kill(pid, signal.SIGKILL)
            _, status, usage = os.wait4(pid, 0)
    if not chunks:
        if os.WIFSIGNALED(status) and os.WTERMSIG(status) in (signal.SIGKILL, signal.SIGXCPU):
            used = usage.ru_utime + usage.ru_stime
            raise TimeLimitExceeded(f"time limit exceeded: not finished within {cpu_limit:g} CPU s "
                                    f"(killed after {used:.1f} CPU s)")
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
        The point; its ``time_limit`` option (CPU seconds) runs it in a child process killed
        after them, its ``repeat`` option only enters its seed.
    root_seed : int
        Root seed of the sweep; the point's own seed is :func:`point_seed`.
    function : callable, optional
        The adapter (looked up from the registry when None). Passing it explicitly lets
        a registered stand-in run in a worker process that never registered it.

    Returns
    -------
    dict
        The adapter's record with ``status`` (``ok``, ``failed`` for a physical failure,
        ``error`` otherwise or for a steady point without finite gammas), ``point`` (its key),
        ``root_seed`` and ``options``; a failed point's record carries ``failure``
        (:func:`classify_failure`), ``message``, None for the gammas, and its cost.

    Raises
    ------
    InputError
        For bad input to the point (a count, an option).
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
