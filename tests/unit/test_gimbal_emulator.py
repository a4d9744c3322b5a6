"""The in-process SimpleBGC board model, stepped deterministically."""

from __future__ import annotations

import pytest

from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import Frame, FrameParser, encode_v1, encode_v2
from lookout.gimbal.commands import Cmd
from lookout.gimbal.emulator import Emulator, EmulatorConfig


def _speed(emu: Emulator, yaw: float = 0.0, pitch: float = 0.0) -> None:
    emu.feed(encode_v2(Cmd.CONTROL, c.build_control(c.Control.speeds(0.0, pitch, yaw))))


def _replies(emu: Emulator) -> list[Frame]:
    return FrameParser().feed(emu.read())


def test_speed_response_is_first_order() -> None:
    emu = Emulator(EmulatorConfig(tau_s=0.1, latency_s=0.0))
    _speed(emu, yaw=10.0)
    emu.step(0.1)
    assert emu.joint_speeds[2] == pytest.approx(10.0 * (1 - 2.718281828**-1), rel=0.05)
    emu.step(0.9)
    assert emu.joint_angles[2] == pytest.approx(10.0 * (1.0 - 0.1 * (1 - 2.718281828**-10)), rel=0.03)


def test_latency_and_acceleration_limit() -> None:
    emu = Emulator(EmulatorConfig(tau_s=0.0, accel_limit_dps2=100.0, latency_s=0.05))
    _speed(emu, yaw=50.0)
    emu.step(0.04)
    assert emu.joint_speeds[2] == 0.0  # not yet arrived
    emu.step(0.11)
    assert emu.joint_speeds[2] == pytest.approx(10.0, abs=0.2)  # 0.1 s of acceleration at 100 deg/s^2


def test_joint_limits_hold() -> None:
    emu = Emulator(EmulatorConfig(tau_s=0.01, latency_s=0.0, joint_limits=((-45, 45), (-90, 60), (-20, 20))))
    _speed(emu, yaw=200.0, pitch=-200.0)
    emu.step(2.0)
    assert emu.joint_angles[2] == pytest.approx(20.0)
    assert emu.joint_angles[1] == pytest.approx(-90.0)


def test_board_watchdog_stops_motion() -> None:
    emu = Emulator(EmulatorConfig(tau_s=0.01, latency_s=0.0))
    emu.feed(encode_v2(Cmd.CONTROL_CONFIG, c.build_control_config(c.ControlConfig(timeout_ms=200))))
    _speed(emu, yaw=30.0)
    emu.step(0.1)
    assert emu.joint_speeds[2] > 20.0
    emu.step(0.5)
    assert abs(emu.joint_speeds[2]) < 0.1
    assert emu.stats.watchdog_trips == 1


def test_records_when_it_last_drove_and_last_turned() -> None:
    emu = Emulator(EmulatorConfig(tau_s=0.01, latency_s=0.0))
    emu.feed(encode_v2(Cmd.CONTROL_CONFIG, c.build_control_config(c.ControlConfig(timeout_ms=200))))
    _speed(emu, yaw=30.0)
    emu.step(0.1)
    assert emu.driven_until == pytest.approx(emu.t, abs=0.002)
    emu.step(0.5)  # no CONTROL since t = 0: the board's timeout zeroes the speed 200 ms in
    assert emu.driven_until == pytest.approx(0.2, abs=0.002)
    assert 0.2 < emu.turning_until < 0.3  # the axis then slows with its time constant


def test_answers_service_commands() -> None:
    emu = Emulator(EmulatorConfig(latency_s=0.0, firmware=2687))
    emu.feed(encode_v2(Cmd.BOARD_INFO, c.build_board_info_request()))
    emu.feed(encode_v2(Cmd.MOTORS_OFF, c.build_motors_off()))
    emu.feed(encode_v1(Cmd.GET_ANGLES))
    emu.feed(encode_v2(Cmd.REALTIME_DATA_4))
    emu.feed(encode_v2(0x33, b"?"))
    emu.feed(encode_v2(Cmd.CONTROL, b"\x01"))
    emu.step(0.002)
    frames = _replies(emu)
    assert [f.cmd for f in frames] == [
        Cmd.BOARD_INFO,
        Cmd.CONFIRM,
        Cmd.GET_ANGLES,
        Cmd.REALTIME_DATA_4,
        255,
        255,
    ]
    assert c.parse_board_info(frames[0].payload).firmware_str == "2.68b7"
    assert c.parse_confirm(frames[1].payload).cmd == Cmd.MOTORS_OFF
    assert not emu.motors_on
    assert frames[2].version == 1  # answered in the version it was asked in
    assert not rt.parse_realtime_data_4(frames[3].payload).motors_on
    assert c.parse_error(frames[4].payload).code == c.ErrorCode.UNKNOWN_COMMAND
    assert c.parse_error(frames[5].payload).code == c.ErrorCode.WRONG_PARAMS


def test_confirms_control_until_no_confirm() -> None:
    emu = Emulator(EmulatorConfig(latency_s=0.0))
    _speed(emu)
    emu.step(0.002)
    assert [f.cmd for f in _replies(emu)] == [Cmd.CONFIRM]
    emu.feed(encode_v2(Cmd.CONTROL_CONFIG, c.build_control_config(c.ControlConfig(no_confirm=True))))
    _speed(emu)
    emu.step(0.002)
    assert [c.parse_confirm(f.payload).cmd for f in _replies(emu)] == [Cmd.CONTROL_CONFIG]


def test_stream_interval_pushes_custom_telemetry() -> None:
    emu = Emulator(EmulatorConfig(latency_s=0.0, start_joint_angles=(0.0, -10.0, 5.0)))
    flags = c.CustomFlag.IMU_ANGLES | c.CustomFlag.FRAME_CAM_ANGLE
    stream = rt.StreamInterval(Cmd.REALTIME_DATA_CUSTOM, 20, flags)
    emu.feed(encode_v2(Cmd.DATA_STREAM_INTERVAL, rt.build_stream_interval(stream)))
    emu.step(1.0)
    frames = _replies(emu)
    assert frames[0].cmd == Cmd.CONFIRM
    samples = [rt.parse_realtime_custom(f.payload, flags) for f in frames[1:]]
    assert 48 <= len(samples) <= 51
    assert samples[-1].frame_cam_angles == pytest.approx((0.0, -10.0, 5.0), abs=c.ANGLE_UNIT)


def test_angle_mode_reaches_target_and_confirms_auto_task() -> None:
    emu = Emulator(EmulatorConfig(latency_s=0.0))
    axis = c.AxisControl(c.Mode.ANGLE, 40.0, 30.0, c.ModeFlag.AUTO_TASK)
    emu.feed(
        encode_v2(
            Cmd.CONTROL,
            c.build_control(c.Control(c.AxisControl(c.Mode.ANGLE), c.AxisControl(c.Mode.ANGLE), axis)),
        )
    )
    emu.step(3.0)
    assert emu.joint_angles[2] == pytest.approx(30.0, abs=1.0)
    confirms = [c.parse_confirm(f.payload) for f in _replies(emu) if f.cmd == Cmd.CONFIRM]
    assert c.Confirm(Cmd.CONTROL, 1) in confirms


def test_faults_are_seeded_and_survivable() -> None:
    def run(seed: int) -> tuple[int, int]:
        emu = Emulator(
            EmulatorConfig(latency_s=0.0, drop_rate=0.01, corrupt_rate=0.01, noise_deg=0.1, seed=seed)
        )
        stream = rt.StreamInterval(Cmd.REALTIME_DATA_4, 5)
        emu.feed(encode_v2(Cmd.DATA_STREAM_INTERVAL, rt.build_stream_interval(stream)))
        parser = FrameParser()
        for _ in range(100):
            _speed(emu, yaw=5.0)
            emu.step(0.01)
            parser.feed(emu.read())
        return parser.stats.frames, parser.stats.errors

    assert run(3) == run(3)
    frames, errors = run(3)
    assert frames > 20
    assert errors > 0
