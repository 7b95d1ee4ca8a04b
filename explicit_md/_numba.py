"""numba settings for the MD kernels: cache only where the cache directory is writable."""

from __future__ import annotations

import os
import tempfile


def _cache_writable() -> bool:
    # numba writes its cache next to the source (__pycache__) or in NUMBA_CACHE_DIR; on a
    # read-only install neither may be writable, and numba would then raise at decoration.
    target = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(os.path.dirname(__file__), "__pycache__")
    try:
        os.makedirs(target, exist_ok=True)
        with tempfile.TemporaryFile(dir=target):
            pass
        return True
    except OSError:
        return False


#: Whether ``numba.njit(cache=...)`` may be used.
CACHE = _cache_writable()
