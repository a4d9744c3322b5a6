"""Watchdog, speed/acceleration clamping, soft joint limits and the control tick, on a fake clock."""

from __future__ import annotations

import pytest

from lookout.errors import ConfigError
from lookout.gimbal import commands as c
from lookout.gimbal.driver_config import DriverConfig, driver_config
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.safety import (
    ControlCore,
    ControlStep,
    MotionLimits,
    RequestWatchdog,
    SpeedShaper,
    braking_speed,
)
from lookout.settings import load_settings

DT = 0.0125


def _tel(t: float, yaw: float = 0.0) -> Telemetry:
    return Telemetry(t, (0.0, 0.0, yaw), (0.0, 0.0, yaw))


def test_watchdog_fires_once_and_recovers() -> None:
    dog = RequestWatchdog(0.1)
    assert not dog.fresh(0.0)
    assert dog.update(0.0) is None
    dog.post(1.0)
    assert dog.fresh(1.05)
    assert dog.update(1.05) is None
    assert dog.update(1.11) == "fired"
    assert dog.update(1.5) is None
    dog.post(1.6)
    assert dog.update(1.6) == "recovered"
    assert dog.trips == 1


def test_shaper_clamps_speed_and_acceleration() -> None:
    shaper = SpeedShaper(
        MotionLimits(max_speed_dps=50.0, max_accel_dps2=400.0, joint_limits=(None, None, None))
    )
    first = shaper.shape((0.0, 0.0, 1000.0), None, DT)
    assert first[2] == pytest.approx(400.0 * DT)
    for _ in range(100):
        out = shaper.shape((0.0, -1000.0, 1000.0), None, DT)
    assert out[2] == pytest.approx(50.0)
    assert out[1] == pytest.approx(-50.0)


def test_braking_speed_stops_in_distance() -> None:
    assert braking_speed(0.0, 100.0, DT) == 0.0
    assert braking_speed(-1.0, 100.0, DT) == 0.0
    assert braking_speed(50.0, 100.0, DT) == pytest.approx(100.0, rel=0.05)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_soft_limit_holds_while_pushing_into_it(direction: float) -> None:
    limits = MotionLimits(max_speed_dps=180.0, max_accel_dps2=720.0, joint_limits=(None, None, (-30.0, 30.0)))
    shaper = SpeedShaper(limits)
    yaw, peak = 0.0, 0.0
    for _ in range(400):  # 5 s of full-speed requests towards the limit
        v = shaper.shape((0.0, 0.0, 180.0 * direction), (0.0, 0.0, yaw), DT)[2]
        yaw += v * DT
        peak = max(peak, abs(yaw))
    assert peak <= 30.0 - limits.soft_margin_deg + 0.5
    assert abs(yaw) > 30.0 - limits.soft_margin_deg - 2.0  # it still got close
    back = shaper.shape((0.0, 0.0, -20.0 * direction), (0.0, 0.0, yaw), DT)[2]
    assert back * direction < 0  # moving away from the limit is always allowed


def test_core_zero_without_request_and_after_watchdog() -> None:
    core = ControlCore(MotionLimits(joint_limits=(None, None, None)), watchdog_s=0.1)
    assert core.tick(0.0, _tel(0.0)).speeds == (0.0, 0.0, 0.0)
    core.request(SpeedCommand(yaw_dps=10.0), 0.0)
    t, speeds = 0.0, (0.0, 0.0, 0.0)
    while t < 0.09:
        t += DT
        speeds = core.tick(t, _tel(t)).speeds
    assert speeds[2] == pytest.approx(10.0)
    events: list[str] = []
    while t < 0.3:
        t += DT
        decision = core.tick(t, _tel(t))
        events += decision.events
    assert decision.speeds == (0.0, 0.0, 0.0)
    assert events == ["watchdog"]
    core.request(SpeedCommand(yaw_dps=5.0), t)
    assert core.tick(t + DT, _tel(t)).events == ("watchdog_recovered",)


def test_core_stops_when_telemetry_goes_stale() -> None:
    core = ControlCore(
        MotionLimits(joint_limits=(None, None, None)), watchdog_s=10.0, telemetry_timeout_s=0.5
    )
    core.request(SpeedCommand(yaw_dps=10.0), 0.0)
    assert core.tick(0.1, _tel(0.0)).speeds[2] > 0
    decision = core.tick(0.7, _tel(0.0))
    assert decision.speeds == (0.0, 0.0, 0.0)
    assert decision.events == ("telemetry_lost",)
    assert core.tick(0.8, _tel(0.8)).events == ("telemetry_recovered",)


def test_control_step_applies_signs_and_homing() -> None:
    step = ControlStep(MotionLimits(joint_limits=(None, None, None)), 0.1, 0.5, signs=(1.0, -1.0, -1.0))
    step.core.request(SpeedCommand(yaw_dps=0.1, pitch_dps=0.1), 0.0)
    payload, _ = step.payload(0.01, _tel(0.0), None)
    control = c.parse_control(payload)
    assert control.yaw.mode == c.Mode.SPEED
    assert control.yaw.speed_dps < 0
    assert control.pitch.speed_dps < 0
    home = c.Control.angles(0.0, 0.0, 0.0, 20.0)
    assert c.parse_control(step.payload(0.02, _tel(0.0), home)[0]).yaw.mode == c.Mode.ANGLE


def test_gimbal_settings_reject_bad_signs_and_limits() -> None:
    with pytest.raises(ConfigError, match="axis sign"):
        load_settings(gimbal={"axis_signs": (1.0, 0.5, 1.0)})
    with pytest.raises(ConfigError, match="low < high"):
        load_settings(gimbal={"yaw_limits_deg": (10.0, -10.0)})


@pytest.mark.parametrize(
    ("field", "value", "why"),
    [
        ("board_timeout_ms", 0, "cannot be switched off"),
        ("board_timeout_ms", 1000, "at most 250"),
        ("host_timeout_s", 0.0, "host_timeout_s must be in"),
        ("control_timeout_s", 5.0, "control_timeout_s must be in"),
    ],
)
def test_driver_config_refuses_a_fail_safe_switched_off(field: str, value: float, why: str) -> None:
    with pytest.raises(ConfigError, match=why):
        DriverConfig(**{field: value})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=why):
        driver_config(None, **{field: value})
