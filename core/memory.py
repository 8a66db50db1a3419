"""Giving freed memory back to the operating system after a big job.

Loading and processing a long log allocates and frees hundreds of MB of temporaries in a
worker thread. glibc keeps what a thread's arena freed for reuse, so the process stays as large
as at its peak (an hour's log: ~1.06 GB resident, of which ~350 MB is free) until it is asked to
trim. Elsewhere (macOS, Windows, musl) this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys


@functools.lru_cache(maxsize=1)
def _malloc_trim():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return libc.malloc_trim  # glibc only: musl has none
    except (OSError, AttributeError):
        return None


def release_freed_memory() -> bool:
    """Return the allocator's free pages to the OS (every arena, ``malloc_trim(0)``); True when
    this platform's allocator can and did release some."""
    trim = _malloc_trim()
    return bool(trim(0)) if trim is not None else False
