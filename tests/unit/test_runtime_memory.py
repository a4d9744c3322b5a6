"""The daemon's allocator setting: a frame-sized buffer is mapped, so given back, after bigger ones."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

# Run in a fresh interpreter: a long-lived process (pytest after many tests) may have a free heap chunk
# big enough for the frame, which glibc uses before it considers mapping anything.
CHECK = textwrap.dedent(
    """
    import ctypes, ctypes.util
    from lookout.runtime.memory import map_large_buffers

    class MallInfo2(ctypes.Structure):
        _fields_ = [(n, ctypes.c_size_t) for n in
                    "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]

    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    libc.free.argtypes = [ctypes.c_void_p]
    libc.mallinfo2.restype = MallInfo2
    assert map_large_buffers()
    libc.free(libc.malloc(8 << 20))  # unset, glibc would now heap-allocate anything up to 8 MiB
    before = libc.mallinfo2().hblkhd
    frame = libc.malloc(1920 * 1080 * 3)  # one 1080p BGR frame
    mapped = libc.mallinfo2().hblkhd - before
    libc.free(frame)
    print(mapped, libc.mallinfo2().hblkhd - before)
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_after_a_big_buffer_is_freed_a_frame_sized_one_is_still_mapped() -> None:
    done = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, check=True)
    mapped, left = (int(v) for v in done.stdout.split())
    assert mapped >= 1920 * 1080 * 3, "the frame is mapped, so freeing it gives it back"
    assert left == 0
