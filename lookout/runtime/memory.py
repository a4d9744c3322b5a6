"""Allocator settings for a long run: frame-sized buffers are mapped and unmapped on their own."""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger(__name__)

M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter number
MMAP_THRESHOLD_BYTES = 128 * 1024


def map_large_buffers(threshold: int = MMAP_THRESHOLD_BYTES) -> bool:
    """Have glibc map every allocation of `threshold` bytes or more, and not raise that bound itself.

    By default glibc raises the bound to the largest buffer freed so far, so frames, tensors and
    their copies (100 KiB to a few MiB, made and freed at the frame rate by several threads) then come
    from the heap, fragment it, and the resident size creeps up for many minutes. Mapped, each is
    given back when freed. False (and nothing changed) where the C library is not glibc.
    """
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    ok = bool(mallopt(M_MMAP_THRESHOLD, threshold))
    if not ok:
        log.debug("mallopt(M_MMAP_THRESHOLD, %d) refused", threshold)
    return ok
