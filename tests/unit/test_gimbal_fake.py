"""FakeGimbal: records requests, integrates them on demand, streams telemetry and events."""

from __future__ import annotations

import pytest

from lookout.gimbal.fake import FakeGimbal
from lookout.gimbal.interface import Gimbal, SpeedCommand
from lookout.runtime.clock import FakeClock


async def test_fake_records_moves_and_streams() -> None:
    clock = FakeClock()
    gimbal: Gimbal = FakeGimbal(clock)
    fake = gimbal
    assert isinstance(fake, FakeGimbal)
    samples = gimbal.telemetry()
    events = gimbal.events()
    await gimbal.open()
    gimbal.set_speed(SpeedCommand(yaw_dps=10.0))
    await clock.advance(0.5)
    sample = fake.advance(0.5)
    assert sample.joint_angles[2] == pytest.approx(5.0)
    assert gimbal.latest() == sample
    fake.push_event("watchdog", "stopped")
    await gimbal.close()
    got = [s async for s in samples]
    assert len(got) == 2
    assert got[-1] == sample
    assert [e.kind async for e in events] == ["watchdog"]
    assert fake.commands[0] == (0.0, SpeedCommand(yaw_dps=10.0))
    assert fake.last_command == SpeedCommand()
    assert fake.closed
