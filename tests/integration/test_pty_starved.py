"""The emulated board keeps its own time when the thread serving its pty is starved (as under a loaded
machine, where that thread can wait hundreds of ms for the GIL): an observer still sees its CONTROL
timeout stop it, instead of a board frozen mid-turn."""

from __future__ import annotations

import os
import select
import threading
import time
import tty
from collections.abc import Iterator
from typing import Any

import pytest

from lookout.bench.soak_faults import BoardMonitor
from lookout.gimbal import commands as c
from lookout.gimbal.codec import encode_v2
from lookout.gimbal.commands import Cmd
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.pty_server import PtyServer


class _Starver:
    """Holds the pty's serving thread inside its wait for the line while `held` is set."""

    def __init__(self) -> None:
        self.held = threading.Event()
        self.inside = threading.Event()
        self.free = threading.Event()
        self._select = select.select

    def select(self, *args: Any) -> Any:
        if self.held.is_set() and threading.current_thread().name == "gimbal-emulator":
            self.inside.set()
            self.free.wait(30.0)
        return self._select(*args)


@pytest.fixture
def starver(monkeypatch: pytest.MonkeyPatch) -> Iterator[_Starver]:
    starver = _Starver()
    monkeypatch.setattr(select, "select", starver.select)
    yield starver
    starver.free.set()


def _wait(predicate: Any, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def test_a_starved_serving_thread_does_not_freeze_the_board_past_its_timeout(starver: _Starver) -> None:
    server = PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.001)))
    server.start()
    host = os.open(server.path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(host)
    monitor, started = BoardMonitor(server), False
    try:
        config = c.ControlConfig(timeout_ms=100, no_confirm=True)
        os.write(host, encode_v2(Cmd.CONTROL_CONFIG, c.build_control_config(config)))
        os.write(host, encode_v2(Cmd.CONTROL, c.build_control(c.Control.speeds(0.0, 0.0, 30.0))))

        def turning() -> bool:
            with server.lock:
                return server.emulator.target_speeds[2] > 20.0

        assert _wait(turning), "the board takes the CONTROL"
        starver.held.set()
        assert starver.inside.wait(10.0), "the serving thread waits for the line again"
        monitor.start()
        started = True
        seen_zero = _wait(lambda: bool(monitor.samples) and monitor.now()[1] == 0.0)
        still_held = not starver.free.is_set()
        assert still_held
        assert seen_zero, "the board's own 100 ms timeout stopped it while its serving thread was starved"
        with server.lock:
            assert server.emulator.stats.watchdog_trips == 1
    finally:
        starver.free.set()
        if started:
            monitor.stop()
        os.close(host)
        server.stop()
