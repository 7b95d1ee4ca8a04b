"""Progress bars of the CLI: tqdm on stderr, and only when stderr is a terminal.

The packages report progress as a callable taking the fraction done (``dsmc.run``,
``explicit_md.run``) or, for many points, through :meth:`Progress.points` (called by
:func:`validation.sweep.run_points` with points done and points in all). :class:`Progress`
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
        stream = stream or sys.stderr
        try:
            tty = stream.isatty()
        except (AttributeError, ValueError):  # a closed or unusual stream
            tty = False
        self.enabled = tty and not quiet
        size = None  # tqdm follows the terminal's size, but draws nothing in a pty of size 0 x 0
        if self.enabled:
            try:
                if 0 in os.get_terminal_size(stream.fileno()):
                    size = (80, 24)
            except (AttributeError, OSError, ValueError):
                size = (80, 24)
        self._scale = total
        self._lock = threading.Lock()  # the MD reports from its worker threads
        self.bar = tqdm(total=total if total is not None else 100, desc=label, file=stream,
                        unit=unit if total is not None else "%", unit_scale=total is not None,
                        disable=not self.enabled, delay=delay, dynamic_ncols=size is None, ncols=size and size[0], nrows=size and size[1], leave=True,
                        bar_format=None if total is not None else
                        "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]")

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        f = min(max(float(fraction), 0.0), 1.0)
        with self._lock:
            self.bar.update(round(f * self.bar.total) - self.bar.n)

    def points(self, done: int, total: int) -> None:
        """``done`` of ``total`` points finished (points read back from a file count as done)."""
        if not self.enabled:
            return
        with self._lock:
            if self.bar.unit != "pt":  # first call: points already done do not count in the rate
                self.bar.reset(total=total)
                self.bar.unit, self.bar.unit_scale, self.bar.bar_format = "pt", False, None
                self.bar.initial = self.bar.n = self.bar.last_print_n = done
            self.bar.total = total
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
