"""The numba decorator every compiled kernel of needlebath uses: cached where possible,
never an error where no cache directory is writable."""

from __future__ import annotations

import numba


def jit(**options):
    """``numba.njit(cache=True, nogil=True, error_model="numpy", **options)``.

    Falls back to no caching when numba finds no writable cache location (a read-only
    install with an unusable NUMBA_CACHE_DIR and home directory): numba raises
    RuntimeError("cannot cache function ...: no locator available") at decoration time.
    ``error_model="numpy"`` (the default): float division by zero gives inf/nan instead of
    a Python exception check in the inner loop (inputs are validated before the kernels
    run); the MD's event kernels keep ``error_model="python"``.
    """
    settings = dict(nogil=True, error_model="numpy")
    settings.update(options)

    def decorate(func):
        try:
            return numba.njit(cache=True, **settings)(func)
        except (RuntimeError, OSError):
            return numba.njit(cache=False, **settings)(func)
    return decorate
