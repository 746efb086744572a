"""Give freed memory back to the system between the mix's stages (issue 17's bound of 1 KB
per input triangle).

Freed arrays are not always returned: glibc's malloc keeps the pages of each thread's arena,
and raises its mmap threshold after large frees, so a stage's freed arrays stay resident
while the next stage grows the heap elsewhere. ``malloc_trim(0)`` hands every arena's free
pages back. A no-op where the C library has no ``malloc_trim`` (musl, macOS, Windows).
"""

from __future__ import annotations

import ctypes
import ctypes.util

_trim = None


def release() -> None:
    """Return the heap's free pages to the system (glibc's ``malloc_trim(0)``), where the C
    library can; a few milliseconds."""
    global _trim
    if _trim is None:
        try:
            _trim = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
        except (OSError, AttributeError):
            _trim = False
    if _trim:
        _trim(0)
