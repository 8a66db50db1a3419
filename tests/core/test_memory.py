"""After a big job the process gives its freed memory back (imuscope.core.memory)."""

from __future__ import annotations

import sys
import threading

import numpy as np
import pytest

from imuscope.core.memory import release_freed_memory

psutil = pytest.importorskip("psutil")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc_trim")
def test_memory_a_worker_thread_freed_leaves_the_process_once_released():
    def job(kept: list):
        # 300 MB of chunks below the allocator's mmap threshold, as parsing and processing make;
        # the last one stays referenced, so the heap cannot simply shrink from its top
        chunks = [np.ones(8192) for _ in range(4800)]
        kept.append(chunks[-1])

    kept: list = []
    worker = threading.Thread(target=job, args=(kept,))
    worker.start()
    worker.join()
    process = psutil.Process()
    held_mb = process.memory_info().rss / 1e6
    assert release_freed_memory()
    released_mb = held_mb - process.memory_info().rss / 1e6
    assert released_mb > 150, (
        f"only {released_mb:.0f} MB of the 300 MB freed went back to the system"
    )
    assert kept[0].sum() == 8192  # what is still used is untouched
