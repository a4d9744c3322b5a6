"""Whole frames or a count of what went out: write_all on a non-blocking pipe that fills up."""

from __future__ import annotations

import contextlib
import fcntl
import os
import threading
from collections.abc import Iterator

import pytest

from lookout.gimbal.wire import write_all


@pytest.fixture
def small_pipe() -> Iterator[tuple[int, int]]:
    """A non-blocking pipe with a one-page buffer, filled to the brim."""
    r, w = os.pipe()
    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, 4096)
    os.set_blocking(w, False)
    os.write(w, bytes(4096))
    yield r, w
    os.close(r)
    os.close(w)


def test_a_full_line_takes_nothing_and_that_is_said_as_zero(small_pipe: tuple[int, int]) -> None:
    _, w = small_pipe
    assert write_all(w, bytes(100)) == 0


def test_a_frame_cut_short_is_finished_when_the_line_drains(small_pipe: tuple[int, int]) -> None:
    r, w = small_pipe
    os.read(r, 4096)  # room for one page: a 5000-byte write goes out in part
    drained = threading.Event()

    def drain() -> None:
        while not drained.is_set():
            with contextlib.suppress(BlockingIOError):
                os.read(r, 65536)

    os.set_blocking(r, False)
    reader = threading.Thread(target=drain)
    reader.start()
    try:
        assert write_all(w, bytes(5000), timeout_s=2.0) == 5000
    finally:
        drained.set()
        reader.join()


def test_a_frame_cut_short_on_a_line_that_never_drains_reports_the_count(small_pipe: tuple[int, int]) -> None:
    r, w = small_pipe
    os.read(r, 4096)  # room for one page: a 5000-byte write goes out in part
    sent = write_all(w, bytes(5000), timeout_s=0.01)
    assert 0 < sent < 5000
