"""PtyServer as a cable: unplugged, the port goes away and the board runs on; plugged back, the same link
leads to a new pty; injected noise reaches the host."""

from __future__ import annotations

import os
import select
import time
from pathlib import Path

from lookout.gimbal.emulator import Emulator
from lookout.gimbal.pty_server import PtyServer


def _read(fd: int, timeout_s: float = 2.0) -> bytes:
    readable, _, _ = select.select([fd], [], [], timeout_s)
    return os.read(fd, 4096) if readable else b""


def test_unplug_and_replug_keep_the_board_running_behind_the_same_link(tmp_path: Path) -> None:
    link = tmp_path / "gimbal"
    server = PtyServer(Emulator(), link=link)
    server.start()
    try:
        host = os.open(link, os.O_RDWR | os.O_NOCTTY)
        server.inject(b"\x24\x00\xff\xff")
        assert _read(host) == b"\x24\x00\xff\xff"
        server.unplug()
        assert not server.plugged
        assert not link.exists()
        with server.lock:
            board_t = server.emulator.t
        time.sleep(0.2)
        with server.lock:
            assert server.emulator.t > board_t, "the board steps on while unplugged"
        try:
            hung_up = os.read(host, 1) == b""  # end of file, or EIO: the other side is gone
        except OSError:
            hung_up = True
        assert hung_up, "the host's port reports the cable gone"
        os.close(host)
        assert server.replug() == str(link)
        assert server.plugged
        assert os.readlink(link) == server.tty_path
        host = os.open(link, os.O_RDWR | os.O_NOCTTY)
        server.inject(b"noise")
        assert _read(host) == b"noise"
        os.close(host)
    finally:
        server.stop()
