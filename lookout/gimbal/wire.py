"""Writing whole frames to a non-blocking serial descriptor: a frame cut short corrupts the next one."""

from __future__ import annotations

import os
import select
import time


def write_all(fd: int, data: bytes, timeout_s: float = 0.005) -> int:
    """Write `data` to `fd`; once a first byte went out, keep at it for up to `timeout_s`.

    Returns the bytes written: 0 when the line took none (the frame is dropped whole, harmless),
    len(data) when it took all, anything between when the frame was cut short (the caller must say
    so). OSError (the port went away) propagates.
    """
    try:
        sent = os.write(fd, data)
    except BlockingIOError:
        return 0
    deadline = time.monotonic() + timeout_s
    while sent < len(data):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        select.select([], [fd], [], left)
        try:
            sent += os.write(fd, data[sent:])
        except BlockingIOError:
            continue
    return sent
