"""The host's check of the control loop's heartbeat, with the thread loop and fake I/O (real time, short)."""

from __future__ import annotations

import asyncio
import threading

from lookout.gimbal import commands as c
from lookout.gimbal.control_runner import ControlRunner
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.interface import SpeedCommand, Telemetry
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


async def test_a_tick_stuck_in_its_write_is_followed_by_zero_and_release_once_it_lands() -> None:
    hang, released = threading.Event(), threading.Event()
    writes: list[bytes] = []
    events: list[tuple[str, str, bool]] = []

    clock = MonotonicClock()

    def write(cmd: int, payload: bytes) -> bool:
        if hang.is_set() and threading.current_thread().name == "gimbal-control":
            released.wait(5.0)  # the tick's speed frame is stuck in the write, past the stop
        writes.append(payload)
        return True

    runner = ControlRunner(
        "unused",
        DriverConfig(loop="thread", rt_priority=None),
        clock,
        write,
        lambda kind, message, fatal: events.append((kind, message, fatal)),
        lambda: Telemetry(clock.now(), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    )
    await runner.start(True)
    try:
        for _ in range(250):
            runner.request(SpeedCommand(yaw_dps=20.0), clock.now())
            if writes and c.parse_control(writes[-1]).yaw.speed_dps != 0.0:
                break
            await asyncio.sleep(0.02)
        assert c.parse_control(writes[-1]).yaw.speed_dps != 0.0, "the loop turns yaw"
        hang.set()
        for _ in range(250):
            if any(kind == "fatal" for kind, _, _ in events):
                break
            await asyncio.sleep(0.02)
        assert [e[0] for e in events if e[2]] == ["fatal"]
        released.set()  # the stuck frame reaches the line after the stop's zero and release
        await runner.stop()  # joins the control thread: whatever it wrote is in `writes`
        controls = [c.parse_control(p) for p in writes]
        last_release = max(i for i, x in enumerate(controls) if x == c.Control.release())
        assert last_release == len(controls) - 1, "nothing may follow the final release"
        zero = controls[-2]
        assert all(a.mode == c.Mode.SPEED and a.speed_dps == 0.0 for a in zero.axes)
    finally:
        released.set()
        await runner.stop()
