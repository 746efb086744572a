"""Freed memory back to the system between stages (skinmixer.memory)."""

import sys

import numpy as np

from skinmixer import memory


def _rss_kib() -> int:
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS"):
            return int(line.split()[1])
    return 0


def test_release_hands_freed_heap_pages_back():
    memory.release()
    if not sys.platform.startswith("linux"):
        return
    # Many mid-sized arrays (under the mmap threshold: from the heap), all but the last freed:
    # the heap cannot shrink past the live one, so their pages stay resident until trimmed.
    keep = [np.ones(7_000) for _ in range(4_000)]     # 56 KB each, 224 MB
    last = np.ones(7_000)
    del keep
    before = _rss_kib()
    memory.release()
    assert memory._trim, "glibc's malloc_trim not found"
    assert _rss_kib() < before - 50_000, (before, _rss_kib())
    del last
