"""Numba compilation for the twin's sample-by-sample kernels, cached on disk where that is possible.

``cache=True`` keeps the machine code in ``__pycache__`` next to the source (else numba's user-wide cache
directory), so a process pays the compile once per installation; with no writable place the kernels are
compiled in memory, as numba does without a cache.
"""
from __future__ import annotations

import numba


def kernel(f):
    """``numba.njit(cache=True, nogil=True)`` of ``f``, or without the cache where numba finds no writable place."""
    try:
        return numba.njit(cache=True, nogil=True)(f)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available" (no writable place)
        return numba.njit(cache=False, nogil=True)(f)
