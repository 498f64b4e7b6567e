"""Handing freed heap memory back to the operating system."""
from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.lru_cache(maxsize=1)
def _libc():
    name = ctypes.util.find_library("c")
    try:
        lib = ctypes.CDLL(name) if name else None
    except OSError:
        return None
    return lib if lib is not None and hasattr(lib, "malloc_trim") else None


def release_heap() -> bool:
    """Return the heap's free pages to the system (glibc's ``malloc_trim(0)``); a no-op where the
    C library has no such call. Returns whether it ran.

    Why: a loop of many small solves between large whole-mesh arrays (the coarse fill's fairing,
    hole by hole) leaves the freed memory scattered through the heap, where glibc keeps it, and
    the process's later peak grows by it (170 MB on a 1.4 M-face scan of 100 holes). One call
    after such a loop costs about a millisecond and nothing in the results."""
    lib = _libc()
    if lib is None:
        return False
    lib.malloc_trim(0)
    return True
