"""Progress bars of the CLI: tqdm on stderr, and only when stderr is a terminal.

The packages report progress as a callable taking the fraction done (``dsmc.run``,
``explicit_md.run``) or, for many points, through :meth:`Progress.points` (called by
:func:`needlebath.validation.executors.run_points` with points done and points in all). :class:`Progress`
turns either into a tqdm bar counting collisions or points, with the time left. It draws
nothing when ``quiet`` is set or stderr is not a terminal (a pipe, a file, a CI log), so a
JSON record on stdout is never mixed with progress.
"""

from __future__ import annotations

import os
import sys
import threading

from tqdm.auto import tqdm

__all__ = ["Progress"]


class Progress:
    """A tqdm bar fed with the fraction done (``bar(0.3)``) or a count (``bar.points(3, 10)``).

    Parameters
    ----------
    label : str
        Text in front of the bar.
    total : int, optional
        What the fraction is a fraction of (collisions), shown as counts; None shows the
        fraction as a percentage until :meth:`points` gives a total.
    unit : str
        Unit of the counts (``"coll"``, ``"pt"``).
    quiet : bool
        Draw nothing.
    stream : file, optional
        Where to draw (default stderr); drawn only if it is a terminal.
    delay : float
        Seconds before the bar first appears (short runs print nothing).
    """

    def __init__(self, label: str, *, total: int | None = None, unit: str = "it", quiet: bool = False,
                 stream=None, delay: float = 0.5):
        self.stream = stream or sys.stderr
        try:
            tty = self.stream.isatty()
        except (AttributeError, ValueError):  # a closed or unusual stream
            tty = False
        self.enabled = tty and not quiet
        self.label, self.total, self.unit, self.delay = label, total, unit, delay
        self.bar = None  # made at the first report, once its total is known
        self._lock = threading.Lock()  # the MD reports from its worker threads

    def _make(self, total: int, unit: str, initial: int = 0, scale: bool = False):
        size = None  # tqdm follows the terminal's size, but draws nothing in a pty of size 0 x 0
        try:
            if 0 in os.get_terminal_size(self.stream.fileno()):
                size = (80, 24)
        except (AttributeError, OSError, ValueError):
            size = (80, 24)
        self.bar = tqdm(total=total, initial=initial, desc=self.label, file=self.stream, unit=unit,
                        unit_scale=scale, delay=self.delay, leave=True, dynamic_ncols=size is None,
                        ncols=size and size[0], nrows=size and size[1])

    def __call__(self, fraction: float) -> None:
        """The fraction done, 0..1 (of the collisions ``total``, or shown as a percentage)."""
        if not self.enabled:
            return
        f = min(max(float(fraction), 0.0), 1.0)
        with self._lock:
            if self.bar is None:
                if self.total is None:
                    self._make(100, "%")
                else:
                    self._make(self.total, self.unit, scale=True)
            self.bar.update(round(f * self.bar.total) - self.bar.n)

    def points(self, done: int, total: int) -> None:
        """``done`` of ``total`` points finished (points read back from a file count as done,
        but not in the rate, hence in the time left).

        Parameters
        ----------
        done : int
            Points finished.
        total : int
            Points in the run.
        """
        if not self.enabled:
            return
        with self._lock:
            if self.bar is None:
                self._make(total, "pt", initial=done)
            self.bar.total = total
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        """Finish the bar: draw its last state and end its line (nothing when none is drawn)."""
        if self.bar is not None:
            self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
