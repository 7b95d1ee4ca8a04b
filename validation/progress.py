"""A small progress bar on stderr, shown only when stderr is a terminal."""

from __future__ import annotations

import sys
import time


class Progress:
    """Call with the fraction done (0..1); draws at most ten times a second.

    Silent when stderr is not a terminal, or until ``delay`` seconds have passed, so
    short runs print nothing.
    """

    def __init__(self, label: str, *, delay: float = 2.0, stream=None, enabled=None):
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()
        self.delay = delay
        self._last = 0.0
        self._drawn = False

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.t0 < self.delay or now - self._last < 0.1:
            return
        self._last = now
        f = min(max(fraction, 0.0), 1.0)
        elapsed = now - self.t0
        eta = elapsed * (1 - f) / f if f > 0 else float("nan")
        bar = "#" * int(30 * f)
        self.stream.write(f"\r{self.label} [{bar:<30}] {100 * f:5.1f}%  {elapsed:6.1f}s  eta {eta:6.1f}s")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
