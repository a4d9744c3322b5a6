"""SimpleBGC telemetry payloads: REALTIME_DATA_4, REALTIME_DATA_CUSTOM, DATA_STREAM_INTERVAL, GET_ANGLES."""

from __future__ import annotations

import struct
from dataclasses import dataclass

from lookout.errors import GimbalProtocolError
from lookout.gimbal.commands import (
    ACC_UNIT,
    ANGLE20_UNIT,
    ANGLE_UNIT,
    GYRO_UNIT,
    SPEED_UNIT,
    CustomFlag,
    Vec3,
    from_raw,
    need_size,
    to_raw,
)
from lookout.gimbal.interface import Telemetry

ZERO: Vec3 = (0.0, 0.0, 0.0)
STREAM_FLAGS = CustomFlag.IMU_ANGLES | CustomFlag.FRAME_CAM_ANGLE | CustomFlag.GYRO | CustomFlag.ACC
"""The REALTIME_DATA_CUSTOM fields LookOut streams: everything Telemetry holds."""


@dataclass(frozen=True, slots=True)
class RealtimeData:
    """Decoded realtime telemetry (roll, pitch, yaw; deg, deg/s, g); fields a reply lacks stay zero."""

    imu_angles: Vec3 = ZERO
    target_angles: Vec3 = ZERO
    target_speed: Vec3 = ZERO
    frame_cam_angles: Vec3 = ZERO
    gyro: Vec3 = ZERO
    acc: Vec3 = ZERO
    frame_cam_rate: Vec3 = ZERO
    timestamp_ms: int = 0
    frame_imu_angles: Vec3 = ZERO
    serial_errors: int = 0
    system_error: int = 0
    cycle_time_us: int = 0
    battery_v: float = 0.0
    motors_on: bool = False
    motor_power: tuple[int, int, int] = (0, 0, 0)
    current_ma: int = 0
    system_state_flags: int = 0
    present: CustomFlag = CustomFlag.NONE


# ---------------------------------------------------------------- REALTIME_DATA_4

RT4_SIZE = 124


def build_realtime_data_4(data: RealtimeData) -> bytes:
    """The 124-byte REALTIME_DATA_4 reply (fields LookOut does not model are zero)."""
    out = bytearray(RT4_SIZE)
    for i in range(3):
        struct.pack_into("<hh", out, 4 * i, to_raw(data.acc[i], ACC_UNIT), to_raw(data.gyro[i], GYRO_UNIT))
    struct.pack_into("<HH", out, 12, data.serial_errors, data.system_error)
    for offset, vec in ((32, data.imu_angles), (38, data.frame_imu_angles), (44, data.target_angles)):
        struct.pack_into("<3h", out, offset, *(to_raw(v, ANGLE_UNIT) for v in vec))
    struct.pack_into("<H", out, 50, data.cycle_time_us)
    struct.pack_into("<HB", out, 55, round(data.battery_v * 100), 1 if data.motors_on else 0)
    struct.pack_into("<3B", out, 60, *data.motor_power)
    struct.pack_into("<3h", out, 63, *(to_raw(v, ANGLE_UNIT) for v in data.frame_cam_angles))
    struct.pack_into("<H", out, 76, data.current_ma)
    struct.pack_into("<I", out, 102, data.system_state_flags)
    return bytes(out)


def parse_realtime_data_4(payload: bytes) -> RealtimeData:
    """A REALTIME_DATA_4 reply."""
    need_size(payload, RT4_SIZE, "REALTIME_DATA_4")
    pairs = struct.unpack_from("<6h", payload, 0)
    serial_errors, system_error = struct.unpack_from("<HH", payload, 12)
    (cycle,) = struct.unpack_from("<H", payload, 50)
    battery, rt_flags = struct.unpack_from("<HB", payload, 55)
    (current,) = struct.unpack_from("<H", payload, 76)
    (state_flags,) = struct.unpack_from("<I", payload, 102)
    return RealtimeData(
        acc=from_raw(pairs[0::2], ACC_UNIT),
        gyro=from_raw(pairs[1::2], GYRO_UNIT),
        imu_angles=from_raw(struct.unpack_from("<3h", payload, 32), ANGLE_UNIT),
        frame_imu_angles=from_raw(struct.unpack_from("<3h", payload, 38), ANGLE_UNIT),
        target_angles=from_raw(struct.unpack_from("<3h", payload, 44), ANGLE_UNIT),
        frame_cam_angles=from_raw(struct.unpack_from("<3h", payload, 63), ANGLE_UNIT),
        serial_errors=serial_errors,
        system_error=system_error,
        cycle_time_us=cycle,
        battery_v=battery / 100.0,
        motors_on=bool(rt_flags & 1),
        motor_power=struct.unpack_from("<3B", payload, 60),
        current_ma=current,
        system_state_flags=state_flags,
        present=CustomFlag.IMU_ANGLES
        | CustomFlag.TARGET_ANGLES
        | CustomFlag.FRAME_CAM_ANGLE
        | CustomFlag.GYRO
        | CustomFlag.ACC,
    )


# ---------------------------------------------------------------- REALTIME_DATA_CUSTOM

# flag -> (RealtimeData field, struct format of three values, unit)
_CUSTOM_FIELDS: tuple[tuple[CustomFlag, str, str, float], ...] = (
    (CustomFlag.IMU_ANGLES, "imu_angles", "<3h", ANGLE_UNIT),
    (CustomFlag.TARGET_ANGLES, "target_angles", "<3h", ANGLE_UNIT),
    (CustomFlag.TARGET_SPEED, "target_speed", "<3h", GYRO_UNIT),
    (CustomFlag.FRAME_CAM_ANGLE, "frame_cam_angles", "<3h", ANGLE_UNIT),
    (CustomFlag.GYRO, "gyro", "<3h", GYRO_UNIT),
    (CustomFlag.ACC, "acc", "<3h", ACC_UNIT),
    (CustomFlag.FRAME_CAM_RATE, "frame_cam_rate", "<3h", GYRO_UNIT),
    (CustomFlag.IMU_ANGLES_20, "imu_angles", "<3i", ANGLE20_UNIT),
)
_KNOWN_CUSTOM = CustomFlag(sum(int(f) for f, *_ in _CUSTOM_FIELDS))


def _check_custom_flags(flags: int) -> CustomFlag:
    unknown = flags & ~int(_KNOWN_CUSTOM)
    if unknown:
        raise GimbalProtocolError(f"REALTIME_DATA_CUSTOM: unsupported field flags 0x{unknown:x}")
    if flags & CustomFlag.IMU_ANGLES and flags & CustomFlag.IMU_ANGLES_20:
        raise GimbalProtocolError("REALTIME_DATA_CUSTOM: IMU_ANGLES and IMU_ANGLES_20 both asked for")
    return CustomFlag(flags)


def build_realtime_custom_request(flags: CustomFlag) -> bytes:
    """REALTIME_DATA_CUSTOM request: FLAGS u32 plus 6 reserved bytes."""
    return struct.pack("<I", int(_check_custom_flags(flags))) + bytes(6)


def parse_realtime_custom_request(payload: bytes) -> CustomFlag:
    """The field flags of a REALTIME_DATA_CUSTOM request."""
    need_size(payload, 4, "REALTIME_DATA_CUSTOM request", at_least=True)
    return _check_custom_flags(struct.unpack_from("<I", payload, 0)[0])


def custom_size(flags: CustomFlag) -> int:
    """Reply payload size for these flags."""
    flags = _check_custom_flags(flags)
    return 2 + sum(struct.calcsize(fmt) for flag, _, fmt, _ in _CUSTOM_FIELDS if flags & flag)


def build_realtime_custom(data: RealtimeData, flags: CustomFlag) -> bytes:
    """REALTIME_DATA_CUSTOM reply: TIMESTAMP_MS u16, then the flagged fields in bit order."""
    flags = _check_custom_flags(flags)
    out = struct.pack("<H", data.timestamp_ms & 0xFFFF)
    for flag, name, fmt, unit in _CUSTOM_FIELDS:
        if flags & flag:
            lo, hi = (-(2**31), 2**31 - 1) if fmt == "<3i" else (-32768, 32767)
            out += struct.pack(fmt, *(to_raw(v, unit, lo, hi) for v in getattr(data, name)))
    return out


def parse_realtime_custom(payload: bytes, flags: CustomFlag) -> RealtimeData:
    """A REALTIME_DATA_CUSTOM reply, decoded with the flags it was asked for."""
    flags = _check_custom_flags(flags)
    need_size(payload, custom_size(flags), "REALTIME_DATA_CUSTOM")
    values: dict[str, Vec3] = {}
    offset = 2
    for flag, name, fmt, unit in _CUSTOM_FIELDS:
        if flags & flag:
            values[name] = from_raw(struct.unpack_from(fmt, payload, offset), unit)
            offset += struct.calcsize(fmt)
    (stamp,) = struct.unpack_from("<H", payload, 0)
    return RealtimeData(timestamp_ms=stamp, present=flags, **values)  # type: ignore[arg-type]


# ---------------------------------------------------------------- DATA_STREAM_INTERVAL


@dataclass(frozen=True, slots=True)
class StreamInterval:
    """DATA_STREAM_INTERVAL: push command `cmd` every `interval_ms` (0 stops; custom flags for 88)."""

    cmd: int
    interval_ms: int
    custom_flags: CustomFlag = CustomFlag.NONE
    sync_to_data: bool = False


def build_stream_interval(stream: StreamInterval) -> bytes:
    """The 21-byte DATA_STREAM_INTERVAL payload."""
    config = struct.pack("<I", int(stream.custom_flags)) + bytes(4)
    return (
        struct.pack("<BH", stream.cmd, stream.interval_ms)
        + config
        + bytes((int(stream.sync_to_data),))
        + bytes(9)
    )


def parse_stream_interval(payload: bytes) -> StreamInterval:
    """A DATA_STREAM_INTERVAL payload."""
    need_size(payload, 21, "DATA_STREAM_INTERVAL")
    cmd, interval = struct.unpack_from("<BH", payload, 0)
    (flags,) = struct.unpack_from("<I", payload, 3)
    return StreamInterval(cmd, interval, CustomFlag(flags), bool(payload[11]))


# ---------------------------------------------------------------- GET_ANGLES


@dataclass(frozen=True, slots=True)
class Angles:
    """GET_ANGLES reply: per axis IMU angle, target angle (deg) and target speed (deg/s)."""

    imu_angles: Vec3
    target_angles: Vec3
    target_speed: Vec3


def build_angles(angles: Angles) -> bytes:
    """The 18-byte GET_ANGLES reply."""
    return b"".join(
        struct.pack(
            "<3h",
            to_raw(angles.imu_angles[i], ANGLE_UNIT),
            to_raw(angles.target_angles[i], ANGLE_UNIT),
            to_raw(angles.target_speed[i], SPEED_UNIT),
        )
        for i in range(3)
    )


def parse_angles(payload: bytes) -> Angles:
    """A GET_ANGLES reply."""
    need_size(payload, 18, "GET_ANGLES")
    raw = struct.unpack("<9h", payload)
    return Angles(
        from_raw(raw[0::3], ANGLE_UNIT), from_raw(raw[1::3], ANGLE_UNIT), from_raw(raw[2::3], SPEED_UNIT)
    )


def to_telemetry(data: RealtimeData, t: float, signs: Vec3 = (1.0, 1.0, 1.0)) -> Telemetry:
    """A Telemetry sample at host time `t` in LookOut's signs (board signs times `signs`).

    Every triplet is in the board's axis order (roll, pitch, yaw), so the accelerometer's components
    along each axis flip with that axis's sign too."""

    def signed(v: Vec3) -> Vec3:
        return (v[0] * signs[0], v[1] * signs[1], v[2] * signs[2])

    return Telemetry(
        t, signed(data.imu_angles), signed(data.frame_cam_angles), signed(data.gyro), signed(data.acc)
    )
