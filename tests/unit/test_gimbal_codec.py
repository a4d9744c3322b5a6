"""SimpleBGC framing, CRC, every command payload, and a seeded fuzz of the streaming parser."""

from __future__ import annotations

import random

import pytest

from lookout.errors import GimbalProtocolError
from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import Frame, FrameParser, crc16, encode, encode_v1, encode_v2
from lookout.gimbal.commands import Cmd, Mode, ModeFlag

F = c.CustomFlag


def test_crc_check_value() -> None:
    assert crc16(b"123456789") == 0xBCDD


def test_motors_on_v2_bytes() -> None:
    assert encode_v2(Cmd.MOTORS_ON) == bytes.fromhex("244D004D440A")


def test_v1_frame_layout_and_parse() -> None:
    raw = encode_v1(Cmd.MOTORS_OFF, b"\x01\x02")
    assert raw == bytes((0x3E, 109, 2, 111, 1, 2, 3))
    assert FrameParser().feed(raw) == [Frame(109, b"\x01\x02", 1)]


def test_v1_can_be_refused() -> None:
    assert FrameParser(accept_v1=False).feed(encode_v1(5, b"x")) == []


def test_encode_rejects_bad_fields() -> None:
    with pytest.raises(ValueError, match="exceeds"):
        encode_v2(1, bytes(256))
    with pytest.raises(ValueError, match="outside"):
        encode_v2(300)


def _through_wire(cmd: int, payload: bytes) -> bytes:
    frames = FrameParser().feed(encode_v2(cmd, payload))
    assert frames == [Frame(cmd, payload, 2)]
    return frames[0].payload


def test_control_speed_roundtrip_and_units() -> None:
    control = c.Control.speeds(1.0, -12.2, 100.0)
    payload = _through_wire(Cmd.CONTROL, c.build_control(control))
    assert len(payload) == 15
    back = c.parse_control(payload)
    assert [a.mode for a in back.axes] == [Mode.SPEED] * 3
    assert back.yaw.speed_dps == pytest.approx(100.0, abs=c.SPEED_UNIT / 2)
    assert back.pitch.speed_dps == pytest.approx(-12.2, abs=c.SPEED_UNIT / 2)
    assert int.from_bytes(payload[11:13], "little", signed=True) == round(100.0 / c.SPEED_UNIT)


def test_control_high_res_only_where_it_fits() -> None:
    back = c.parse_control(c.build_control(c.Control.speeds(0.0123, 1.0, 50.0, high_res=True)))
    assert back.roll.flags & ModeFlag.HIGH_RES_SPEED
    assert back.roll.speed_dps == pytest.approx(0.0123, abs=0.0006)
    assert not back.yaw.flags & ModeFlag.HIGH_RES_SPEED
    assert back.yaw.speed_dps == pytest.approx(50.0, abs=0.07)


def test_control_angle_and_release() -> None:
    back = c.parse_control(c.build_control(c.Control.angles(0.0, -90.0, 45.0, speed_dps=30.0)))
    assert [a.mode for a in back.axes] == [Mode.ANGLE] * 3
    assert back.pitch.angle_deg == pytest.approx(-90.0)
    assert round(-90.0 / c.ANGLE_UNIT) == -4096  # BaseCam's example: pitch 90 deg is 4096 units
    assert back.yaw.angle_deg == pytest.approx(45.0)
    assert c.build_control(c.Control.release()) == bytes(15)


def test_control_legacy_13_bytes() -> None:
    payload = bytes((int(Mode.SPEED),)) + b"".join(
        v.to_bytes(2, "little", signed=True) for v in (0, 0, 0, 0, 82, 0)
    )
    back = c.parse_control(payload)
    assert back.yaw.mode == Mode.SPEED
    assert back.yaw.speed_dps == pytest.approx(82 * c.SPEED_UNIT)


@pytest.mark.parametrize("payload", [b"", bytes(14), bytes((9,)) + bytes(14)])
def test_control_bad_payloads(payload: bytes) -> None:
    with pytest.raises(GimbalProtocolError):
        c.parse_control(payload)


def test_control_config_roundtrip() -> None:
    cfg = c.ControlConfig(
        timeout_ms=250, speed_lpf=(0, 0, 0), acc_limit_dps2=(700, 701, 702), no_confirm=True
    )
    payload = _through_wire(Cmd.CONTROL_CONFIG, c.build_control_config(cfg))
    assert len(payload) == 41
    assert payload[0:2] == (250).to_bytes(2, "little")
    assert payload[29] & 1
    assert c.parse_control_config(payload) == cfg


def test_board_info_roundtrip() -> None:
    info = c.BoardInfo(board_ver=30, firmware=2687, features=0b101, base_firmware=2687)
    payload = _through_wire(Cmd.BOARD_INFO, c.build_board_info(info))
    assert len(payload) == 18
    back = c.parse_board_info(payload)
    assert back == info
    assert back.firmware_str == "2.68b7"
    assert back.board_str == "3.0"
    assert c.BoardInfo(10, 2600).firmware_str == "2.60"
    assert c.build_board_info_request() == b"\0\0"


@pytest.mark.parametrize("confirm", [c.Confirm(67), c.Confirm(90, 1), c.Confirm(85, 1000)])
def test_confirm_roundtrip(confirm: c.Confirm) -> None:
    assert c.parse_confirm(_through_wire(Cmd.CONFIRM, c.build_confirm(confirm))) == confirm


def test_error_both_layouts() -> None:
    old = c.BoardErrorReply(c.ErrorCode.UNKNOWN_COMMAND, b"\x77\0\0\0")
    assert c.parse_error(c.build_error(old)) == old
    new = c.BoardErrorReply(c.ErrorCode.WRONG_PARAMS, b"\1\2\3\4", cmd=90)
    assert len(c.build_error(new)) == 6
    assert c.parse_error(c.build_error(new)) == new
    with pytest.raises(GimbalProtocolError):
        c.parse_error(b"")


def test_motors() -> None:
    assert encode_v2(Cmd.MOTORS_OFF, c.build_motors_off(c.MotorsOffMode.SAFE_STOP))[4] == 2
    assert c.parse_motors_off(b"\x01") == c.MotorsOffMode.BRAKE
    assert c.parse_motors_off(b"") == c.MotorsOffMode.NORMAL
    with pytest.raises(GimbalProtocolError):
        c.parse_motors_off(b"\x07")


SAMPLE = rt.RealtimeData(
    imu_angles=(1.5, -20.0, 100.25),
    target_angles=(0.0, -20.0, 100.0),
    target_speed=(0.0, 1.0, -10.0),
    frame_cam_angles=(1.0, -19.0, 99.0),
    gyro=(0.5, -3.0, 25.0),
    acc=(0.0, -0.34, 0.94),
    frame_cam_rate=(0.0, 2.0, -4.0),
    timestamp_ms=65530,
)


def test_realtime_data_4_roundtrip() -> None:
    data = rt.RealtimeData(**{**_fields(SAMPLE), "motors_on": True, "battery_v": 16.8, "current_ma": 900})
    payload = _through_wire(Cmd.REALTIME_DATA_4, rt.build_realtime_data_4(data))
    assert len(payload) == 124
    back = rt.parse_realtime_data_4(payload)
    assert back.imu_angles == pytest.approx(data.imu_angles, abs=c.ANGLE_UNIT)
    assert back.frame_cam_angles == pytest.approx(data.frame_cam_angles, abs=c.ANGLE_UNIT)
    assert back.gyro == pytest.approx(data.gyro, abs=c.GYRO_UNIT)
    assert back.acc == pytest.approx(data.acc, abs=c.ACC_UNIT)
    assert back.motors_on
    assert back.battery_v == pytest.approx(16.8)
    assert back.current_ma == 900


@pytest.mark.parametrize(
    "flags",
    [
        F.IMU_ANGLES | F.FRAME_CAM_ANGLE | F.GYRO | F.ACC,
        F.IMU_ANGLES_20 | F.TARGET_SPEED | F.FRAME_CAM_RATE,
        F.TARGET_ANGLES,
        F.NONE,
    ],
)
def test_realtime_custom_roundtrip(flags: c.CustomFlag) -> None:
    assert rt.parse_realtime_custom_request(rt.build_realtime_custom_request(flags)) == flags
    payload = _through_wire(Cmd.REALTIME_DATA_CUSTOM, rt.build_realtime_custom(SAMPLE, flags))
    assert len(payload) == rt.custom_size(flags)
    back = rt.parse_realtime_custom(payload, flags)
    assert back.timestamp_ms == 65530
    for flag, name, unit in [
        (F.IMU_ANGLES, "imu_angles", c.ANGLE_UNIT),
        (F.IMU_ANGLES_20, "imu_angles", c.ANGLE20_UNIT),
        (F.TARGET_ANGLES, "target_angles", c.ANGLE_UNIT),
        (F.TARGET_SPEED, "target_speed", c.GYRO_UNIT),
        (F.FRAME_CAM_ANGLE, "frame_cam_angles", c.ANGLE_UNIT),
        (F.GYRO, "gyro", c.GYRO_UNIT),
        (F.ACC, "acc", c.ACC_UNIT),
        (F.FRAME_CAM_RATE, "frame_cam_rate", c.GYRO_UNIT),
    ]:
        if flags & flag:
            assert getattr(back, name) == pytest.approx(getattr(SAMPLE, name), abs=unit)


def test_realtime_custom_rejects_unknown_fields_and_sizes() -> None:
    with pytest.raises(GimbalProtocolError, match="unsupported"):
        rt.build_realtime_custom_request(c.CustomFlag(1 << 5))
    with pytest.raises(GimbalProtocolError):
        rt.parse_realtime_custom(b"\0\0", F.GYRO)


def test_stream_interval_roundtrip() -> None:
    stream = rt.StreamInterval(Cmd.REALTIME_DATA_CUSTOM, 20, F.IMU_ANGLES | F.GYRO, sync_to_data=True)
    payload = _through_wire(Cmd.DATA_STREAM_INTERVAL, rt.build_stream_interval(stream))
    assert len(payload) == 21
    assert rt.parse_stream_interval(payload) == stream


def test_get_angles_roundtrip() -> None:
    angles = rt.Angles((1.0, 2.0, 3.0), (0.0, 0.0, 90.0), (0.0, -5.0, 12.2))
    payload = _through_wire(Cmd.GET_ANGLES, rt.build_angles(angles))
    back = rt.parse_angles(payload)
    assert back.imu_angles == pytest.approx(angles.imu_angles, abs=c.ANGLE_UNIT)
    assert back.target_speed == pytest.approx(angles.target_speed, abs=c.SPEED_UNIT)


def _fields(data: rt.RealtimeData) -> dict[str, object]:
    return {name: getattr(data, name) for name in data.__dataclass_fields__}


# ------------------------------------------------------------------ fuzzing


def _stream(rng: random.Random, n_segments: int) -> tuple[bytes, list[Frame]]:
    """Garbage, corrupted frames, truncated frames and valid frames (v1 and v2) in random order."""
    out = bytearray()
    valid: list[Frame] = []
    for _ in range(n_segments):
        payload = bytes(rng.randrange(256) for _ in range(rng.choice((0, 1, 5, 18, 41, 124))))
        frame = Frame(rng.randrange(256), payload, rng.choice((1, 2, 2, 2)))
        raw = bytearray(encode(frame))
        kind = rng.random()
        if kind < 0.45:
            valid.append(frame)
        elif kind < 0.6:
            pos = rng.randrange(len(raw))
            raw[pos] ^= rng.randrange(1, 256)  # one corrupted byte: the checksum catches it
        elif kind < 0.75:
            raw = raw[: rng.randrange(1, len(raw))]  # truncated
        else:
            raw = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 40)))  # garbage
            raw[rng.randrange(len(raw))] = rng.choice((0x24, 0x3E))  # with a false start byte
        out += raw
    return bytes(out), valid


def _feed_all(chunks: list[bytes]) -> tuple[list[Frame], FrameParser]:
    parser = FrameParser()
    frames: list[Frame] = []
    for chunk in chunks:
        frames += parser.feed(chunk)
    frames += parser.flush()  # end of input: the line goes idle
    return frames, parser


def _is_subsequence(needle: list[Frame], hay: list[Frame]) -> bool:
    it = iter(hay)
    return all(any(x == y for y in it) for x in needle)


def test_fuzz_every_valid_frame_recovered_whole_and_byte_by_byte() -> None:
    rng = random.Random(1234)
    for _ in range(20):
        data, valid = _stream(rng, 40)
        for chunks in ([data], [data[i : i + 1] for i in range(len(data))]):
            frames, parser = _feed_all(chunks)
            assert _is_subsequence(valid, frames)
            assert len(frames) - len(valid) <= 1  # a false frame out of garbage is possible, rarely
            assert parser.pending == 0


def test_fuzz_split_at_every_byte_boundary() -> None:
    rng = random.Random(99)
    data, valid = _stream(rng, 12)
    for cut in range(len(data) + 1):
        frames, _ = _feed_all([data[:cut], data[cut:]])
        assert _is_subsequence(valid, frames), f"cut at {cut}"


def test_fuzz_random_chunks_and_pure_noise_never_raise() -> None:
    rng = random.Random(7)
    parser = FrameParser()
    for _ in range(300):
        parser.feed(bytes(rng.randrange(256) for _ in range(rng.randrange(0, 300))))
    parser.flush()
    assert parser.stats.errors > 0
    good = encode_v2(Cmd.MOTORS_ON)
    assert parser.feed(good) == [Frame(Cmd.MOTORS_ON, b"", 2)]


def test_parser_counts_errors() -> None:
    parser = FrameParser()
    bad = bytearray(encode_v2(Cmd.CONTROL, bytes(15)))
    bad[-1] ^= 0xFF
    assert parser.feed(bytes(bad) + encode_v2(Cmd.MOTORS_ON)) == [Frame(Cmd.MOTORS_ON, b"", 2)]
    assert parser.stats.checksum_errors == 1
    assert parser.stats.frames == 1


# ------------------------------------------------------------------ resynchronising after noise

FALSE_HEADER = bytes((0x24, 0x00, 0xFF, 0xFF))  # '$', command 0, size 255, a matching header checksum


def test_a_false_header_does_not_hold_back_the_frame_behind_it() -> None:
    reply = encode_v2(Cmd.BOARD_INFO, bytes(18))
    parser = FrameParser()
    assert parser.feed(FALSE_HEADER + reply) == [Frame(Cmd.BOARD_INFO, bytes(18), 2)]
    assert parser.pending == 0
    assert parser.stats.discarded_partial == 1
    bytewise = FrameParser()
    got = [f for b in FALSE_HEADER + reply for f in bytewise.feed(bytes((b,)))]
    assert got == [Frame(Cmd.BOARD_INFO, bytes(18), 2)]


def test_a_pending_header_is_given_up_after_stall_s() -> None:
    parser = FrameParser(stall_s=0.05)
    assert parser.feed(FALSE_HEADER + b"\x01\x02", now=0.0) == []
    assert parser.feed(b"", now=0.04) == []
    assert parser.pending == 6  # not yet: the rest of a real frame could still be on its way
    assert parser.feed(b"", now=0.06) == []
    assert parser.pending == 0  # one byte dropped, the rest rescanned: no start byte left
    assert parser.feed(encode_v2(Cmd.MOTORS_ON), now=0.07) == [Frame(Cmd.MOTORS_ON, b"", 2)]


def test_without_the_time_a_pending_header_waits() -> None:
    parser = FrameParser()
    parser.feed(FALSE_HEADER + b"\x01\x02")
    assert parser.pending == 6


def test_v1_frames_refused_cannot_be_faked_by_noise() -> None:
    fake = encode_v1(Cmd.REALTIME_DATA_CUSTOM, bytes(26))
    assert FrameParser(accept_v1=False).feed(fake + encode_v2(Cmd.MOTORS_ON)) == [Frame(Cmd.MOTORS_ON)]


def _noise(rng: random.Random) -> bytes:
    """Line noise: false headers claiming long frames, random bytes with start bytes in them, cut frames."""
    kind = rng.random()
    if kind < 0.4:
        cmd, size = rng.randrange(256), rng.randrange(20, 256)
        return bytes((0x24, cmd, size, (cmd + size) & 0xFF)) + bytes(
            rng.randrange(256) for _ in range(rng.randrange(8))
        )
    if kind < 0.7:
        out = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 30)))
        out[rng.randrange(len(out))] = 0x24
        return bytes(out)
    frame = encode_v2(rng.randrange(256), bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60))))
    return frame[: rng.randrange(1, len(frame))]


def test_fuzz_every_frame_is_delivered_as_soon_as_its_last_byte_arrives() -> None:
    rng = random.Random(2026)
    for _ in range(30):
        data = bytearray()
        ends: list[tuple[int, Frame]] = []
        for _ in range(60):
            if rng.random() < 0.5:
                data += _noise(rng)
            frame = Frame(
                rng.randrange(256), bytes(rng.randrange(256) for _ in range(rng.choice((0, 5, 26, 124))))
            )
            data += encode_v2(frame.cmd, frame.payload)
            ends.append((len(data), frame))
        parser = FrameParser(accept_v1=False)
        got: list[Frame] = []
        pos = 0
        while pos < len(data):
            step = rng.randrange(1, 64)
            got += parser.feed(bytes(data[pos : pos + step]))
            pos = min(len(data), pos + step)
            due = [f for end, f in ends if end <= pos]
            assert _is_subsequence(due, got), f"a frame ending by byte {pos} was held back"


def test_telemetry_applies_axis_signs_to_every_triplet_including_acc() -> None:
    data = rt.RealtimeData(
        imu_angles=(1.0, 2.0, 3.0),
        frame_cam_angles=(4.0, 5.0, 6.0),
        gyro=(7.0, 8.0, 9.0),
        acc=(0.1, 0.2, 0.9),
    )
    tel = rt.to_telemetry(data, 1.5, (1.0, -1.0, -1.0))
    assert tel.imu_angles == (1.0, -2.0, -3.0)
    assert tel.gyro == (7.0, -8.0, -9.0)
    assert tel.acc == pytest.approx((0.1, -0.2, -0.9))
