"""Independent replicas on worker threads: one ordered, stoppable map, progress from the caller.

The simulated rungs run their replicas in numba kernels that release the GIL, so threads
run them in parallel. A replica draws only from its own random stream, so its numbers do
not depend on the thread that runs it; :func:`replica_map` hands back the results in the
order of the items, so sums over replicas do not depend on the number of workers either.

A replica reports the work it has done through a :class:`Tracker` between chunks of its
kernel, and learns there that the run was stopped (an exception in another replica, or
Ctrl-C in the caller); the progress callback is only ever called from the caller's thread.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Callable, Iterable, Iterator

__all__ = ["Stopped", "Tracker", "replica_map"]

#: Seconds between two looks of the caller at the workers (progress, failures).
POLL_SECONDS = 0.2


class Stopped(Exception):
    """Raised inside a replica when its run was stopped (an error elsewhere, or Ctrl-C)."""


class Tracker:
    """Work done per slot and the stop flag of one run.

    Parameters
    ----------
    slots : int
        Number of counters (one per replica, or per batch of replicas).
    total : float
        The work of the whole run, in the units the replicas report (collisions, replicas).
    progress : callable or None
        Called with the fraction done, 0..1, from the caller's thread only.
    sequential : bool
        The replicas run in the caller's thread: :meth:`update` then reports progress itself.
    """

    def __init__(self, slots: int, total: float, progress: Callable[[float], None] | None = None,
                 sequential: bool = True):
        self.done = [0] * slots
        self.total = max(float(total), 1.0)
        self.progress = progress
        self.sequential = sequential
        self.stop = threading.Event()

    def update(self, slot: int, done: float) -> None:
        """From a replica, between two chunks: ``done`` units of slot's work are finished.

        Raises :class:`Stopped` when the run was stopped.

        Parameters
        ----------
        slot : int
            The replica's slot, 0 to slots - 1.
        done : float
            Units of its work finished so far (collisions, or time in L sqrt(M/T)).
        """
        self.done[slot] = done
        if self.stop.is_set():
            raise Stopped
        if self.sequential:
            self.report()

    def check(self) -> None:
        """Raise :class:`Stopped` when the run was stopped."""
        if self.stop.is_set():
            raise Stopped

    def report(self) -> None:
        """Call the progress callback with the fraction done (caller's thread)."""
        if self.progress is not None:
            self.progress(min(sum(self.done) / self.total, 1.0))


def replica_map(func: Callable, items: Iterable, workers: int, tracker: Tracker | None = None,
                window: int | None = None) -> Iterator:
    """Yield ``func(item)`` for every item, in the order of ``items``.

    With one worker (or one item) the items run one after the other in the caller's thread.
    Otherwise they run on ``workers`` threads, at most ``window`` of them submitted ahead of
    the one the caller waits for (default: all), so that a caller summing the results as
    they come keeps only O(window) of them. An exception in any item, or in the caller
    (KeyboardInterrupt), sets ``tracker.stop`` so that the other items end at their next
    :meth:`Tracker.update`, and is raised once every thread has finished.

    Parameters
    ----------
    func : callable
        Called with one item; a replica's run.
    items : iterable
        The items (replicas).
    workers : int
        Threads to run them on (1: in the caller's thread).
    tracker : Tracker, optional
        Progress and stop flag shared with the items.
    window : int, optional
        Most items submitted ahead of the one awaited (default all).

    Returns
    -------
    iterator
        ``func(item)`` for each item, in order.
    """
    items = list(items)
    tracker = tracker if tracker is not None else Tracker(len(items), len(items), None, True)
    if workers == 1 or len(items) <= 1:
        for item in items:
            yield func(item)
            tracker.report()
        return
    window = len(items) if window is None else max(int(window), 1)
    pool = ThreadPoolExecutor(max_workers=min(workers, len(items)))
    futures = {}
    try:
        submitted = 0
        for k in range(len(items)):
            while submitted < len(items) and submitted < k + window:
                futures[submitted] = pool.submit(func, items[submitted])
                submitted += 1
            future = futures.pop(k)
            while True:
                try:
                    result = future.result(timeout=POLL_SECONDS)
                    break
                except FutureTimeout:
                    for other in futures.values():  # a later item failed: stop now, not at its turn
                        if other.done() and other.exception() is not None:
                            raise other.exception()
                    tracker.report()
            tracker.report()
            yield result
    except BaseException:
        tracker.stop.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
