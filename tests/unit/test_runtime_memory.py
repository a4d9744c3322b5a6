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


ARENAS = textwrap.dedent(
    """
    import ctypes, ctypes.util, os, sys, tempfile, threading
    from lookout.runtime.memory import limit_arenas

    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    libc.fopen.restype = ctypes.c_void_p
    libc.fopen.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
    libc.malloc_info.argtypes = [ctypes.c_int, ctypes.c_void_p]
    libc.fclose.argtypes = [ctypes.c_void_p]
    if sys.argv[1] == "limit":
        assert limit_arenas(2)
    start, held = threading.Barrier(8), []

    def work():
        start.wait()
        held.append(libc.malloc(1024))  # each thread's first allocation picks (or makes) its arena

    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    path = os.path.join(tempfile.mkdtemp(), "info.xml")
    f = libc.fopen(path.encode(), b"w")
    libc.malloc_info(0, f)
    libc.fclose(f)
    print(open(path).read().count("<heap nr="))
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_threads_share_at_most_two_malloc_arenas() -> None:
    def heaps(mode: str) -> int:
        done = subprocess.run(
            [sys.executable, "-c", ARENAS, mode], capture_output=True, text=True, check=True
        )
        return int(done.stdout)

    assert heaps("limit") <= 2
    assert heaps("default") > 2, "without the setting, threads get arenas of their own"
