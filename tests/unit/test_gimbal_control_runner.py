"""The host's check of the control loop's heartbeat, with the thread loop and fake I/O (real time, short)."""

from __future__ import annotations

import asyncio
import threading

from lookout.gimbal import commands as c
from lookout.gimbal.control_runner import ControlRunner
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.interface import Telemetry
from lookout.runtime.clock import MonotonicClock


async def test_a_stalled_control_thread_is_halted_the_gimbal_stopped_released_and_it_is_reported() -> None:
    hang, released = threading.Event(), threading.Event()
    writes: list[bytes] = []
    events: list[tuple[str, str, bool]] = []

    def latest() -> Telemetry | None:
        if hang.is_set():
            released.wait(5.0)  # the control thread hangs inside a tick
        return None

    def write(cmd: int, payload: bytes) -> bool:
        writes.append(payload)
        return True

    runner = ControlRunner(
        "unused",
        DriverConfig(loop="thread", rt_priority=None),
        MonotonicClock(),
        write,
        lambda kind, message, fatal: events.append((kind, message, fatal)),
        latest,
    )
    await runner.start(True)
    try:
        await asyncio.sleep(0.1)
        assert writes, "the loop ticks"
        hang.set()
        for _ in range(250):
            if any(kind == "fatal" for kind, _, _ in events):
                break
            await asyncio.sleep(0.02)
        fatal = [e for e in events if e[0] == "fatal"]
        assert len(fatal) == 1
        assert "control thread stalled" in fatal[0][1]
        zero, release = (c.parse_control(p) for p in writes[-2:])
        assert all(a.mode == c.Mode.SPEED and a.speed_dps == 0.0 for a in zero.axes)
        assert release == c.Control.release()
        count = len(writes)
        released.set()  # the thread wakes up: halted, it writes nothing more
        await asyncio.sleep(0.1)
        assert len(writes) == count
    finally:
        released.set()
        await runner.stop()
