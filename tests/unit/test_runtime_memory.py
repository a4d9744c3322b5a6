"""The daemon's allocator setting: a frame-sized buffer is mapped, so given back, after bigger ones."""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

import pytest

from lookout.runtime.memory import map_large_buffers

_FIELDS = "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost"


class _MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in _FIELDS.split()]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_after_a_big_buffer_is_freed_a_frame_sized_one_is_still_mapped() -> None:
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    libc.free.argtypes = [ctypes.c_void_p]
    libc.mallinfo2.restype = _MallInfo2
    assert map_large_buffers()
    libc.free(libc.malloc(8 << 20))  # unset, glibc would now heap-allocate anything up to 8 MiB
    before = libc.mallinfo2().hblkhd
    frame = libc.malloc(921_600)  # one 640x480 RGB frame
    try:
        assert libc.mallinfo2().hblkhd >= before + 921_600, "the frame is mapped, so freeing it returns it"
    finally:
        libc.free(frame)
    assert libc.mallinfo2().hblkhd == before
