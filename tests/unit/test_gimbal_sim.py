"""SimulatedGimbal: deterministic closed-loop stepping through the real codec and control step."""

from __future__ import annotations

import pytest

from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.safety import MotionLimits
from lookout.gimbal.sim import SimulatedGimbal

FRAME = 1 / 30


async def _run(yaw_dps: float, seconds: float, gimbal: SimulatedGimbal) -> list[Telemetry]:
    samples = []
    for _ in range(round(seconds / FRAME)):
        gimbal.set_speed(SpeedCommand(yaw_dps=yaw_dps))
        sample = gimbal.advance(FRAME)
        assert sample is not None
        samples.append(sample)
    return samples


async def test_yaw_moves_deterministically() -> None:
    runs = []
    for _ in range(2):
        gimbal = SimulatedGimbal(Emulator(EmulatorConfig(noise_deg=0.05, seed=11)))
        await gimbal.open()
        runs.append(await _run(10.0, 1.0, gimbal))
        await gimbal.close()
    assert runs[0] == runs[1]
    assert runs[0][-1].joint_angles[2] == pytest.approx(9.5, abs=0.6)
    assert runs[0][-1].t == pytest.approx(1.0 + 0.026, abs=0.02)  # open() ran the board briefly


async def test_watchdog_stops_the_simulated_gimbal() -> None:
    gimbal = SimulatedGimbal()
    events = gimbal.events()
    await gimbal.open()
    await _run(30.0, 0.5, gimbal)
    gimbal.advance(0.6)  # the "host" stalls: no requests
    assert abs(gimbal.emulator.joint_speeds[2]) < 0.5
    await gimbal.close()
    said = [e async for e in events]
    assert [e.kind for e in said] == ["watchdog"]
    assert 0.5 < said[0].t < 1.1  # stamped in sim time: the stall began at 0.5 s
    assert gimbal.emulator.controls()[-1].yaw.mode == 0


async def test_soft_limits_hold_in_simulation() -> None:
    config = DriverConfig(limits=MotionLimits(joint_limits=(None, None, (-10.0, 10.0))))
    gimbal = SimulatedGimbal(config=config)
    await gimbal.open()
    samples = await _run(150.0, 2.0, gimbal)
    await gimbal.close()
    assert max(s.joint_angles[2] for s in samples) <= 10.0
    assert samples[-1].joint_angles[2] > 6.0
