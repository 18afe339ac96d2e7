"""Numba compilation for the twin's sample-by-sample kernels, cached on disk where that is possible.

``cache=True`` keeps the machine code in ``__pycache__`` next to the source (else numba's user-wide cache
directory), so a process pays the compile once per installation; with no writable place the kernels are
compiled in memory, as numba does without a cache.
"""
from __future__ import annotations

import contextlib
import os
import sys
import time

import numba


def kernel(f):
    """``numba.njit(cache=True, nogil=True)`` of ``f``, or without the cache where numba finds no writable place."""
    try:
        return numba.njit(cache=True, nogil=True)(f)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available" (no writable place)
        return numba.njit(cache=False, nogil=True)(f)


def needs_compiling(*dispatchers) -> bool:
    """Whether calling one of ``dispatchers`` (``numba`` dispatchers of :func:`kernel`) will compile it: not yet
    compiled in this process and no index of it in numba's disk cache. Where numba's cache cannot be looked
    into, False (no status line rather than a wrong one)."""
    for d in dispatchers:
        if d.signatures:
            continue
        try:
            index = d._cache._cache_file._index_path
        except AttributeError:  # no disk cache (compiled in memory) or numba's layout changed
            return False
        if not os.path.exists(index):
            return True
    return False


@contextlib.contextmanager
def compile_status(what: str, *dispatchers):
    """Inside: the first calls of ``dispatchers``. If they will compile (:func:`needs_compiling`: seconds, once
    per installation), a status line on stderr before and one with the time after, naming ``what``."""
    if not needs_compiling(*dispatchers):
        yield
        return
    print(f"{what}: compiling (once per installation) ...", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    yield
    print(f"{what}: compiled in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
