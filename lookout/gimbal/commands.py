"""SimpleBGC command ids, units, and payload builders/parsers (little-endian, roll/pitch/yaw order)."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum, IntFlag

from lookout.errors import GimbalProtocolError

ANGLE_UNIT = 360.0 / 16384.0  # deg per raw angle unit (0.02197265625)
ANGLE20_UNIT = 360.0 / 2**20  # deg per unit of the 20-bit angle
SPEED_UNIT = 0.1220740379  # deg/s per unit in CONTROL and GET_ANGLES
HIGH_RES_SPEED_UNIT = 0.001  # deg/s per unit with the HIGH_RES_SPEED flag
GYRO_UNIT = 0.06103701895  # deg/s per unit of gyro, target speed and frame-cam rate in realtime data
ACC_UNIT = 1.0 / 512.0  # g per unit
MAX_SPEED_DPS = 2000.0

Vec3 = tuple[float, float, float]


class Cmd(IntEnum):
    """Command ids used by LookOut (CONTROL doubles as CONFIRM when the board sends it)."""

    REALTIME_DATA_3 = 23
    REALTIME_DATA_4 = 25
    GET_ANGLES_EXT = 61
    CONTROL = 67
    CONFIRM = 67
    GET_ANGLES = 73
    MOTORS_ON = 77
    DATA_STREAM_INTERVAL = 85
    BOARD_INFO = 86
    REALTIME_DATA_CUSTOM = 88
    CONTROL_CONFIG = 90
    MOTORS_OFF = 109
    ERROR = 255


class Mode(IntEnum):
    """CONTROL mode, bits 0-3 of each axis's mode byte."""

    NO_CONTROL = 0
    SPEED = 1
    ANGLE = 2
    SPEED_ANGLE = 3
    RC = 4
    ANGLE_REL_FRAME = 5
    RC_HIGH_RES = 6
    IGNORE = 7
    ANGLE_SHORTEST = 8


class ModeFlag(IntFlag):
    """CONTROL mode flags, bits 4-7 of each axis's mode byte."""

    NONE = 0
    MIX_FOLLOW = 0x10
    TARGET_PRECISE = 0x20
    AUTO_TASK = 0x40
    HIGH_RES_SPEED = 0x80


class CustomFlag(IntFlag):
    """REALTIME_DATA_CUSTOM field flags LookOut understands, in wire order."""

    NONE = 0
    IMU_ANGLES = 1 << 0
    TARGET_ANGLES = 1 << 1
    TARGET_SPEED = 1 << 2
    FRAME_CAM_ANGLE = 1 << 3
    GYRO = 1 << 4
    ACC = 1 << 8
    FRAME_CAM_RATE = 1 << 16
    IMU_ANGLES_20 = 1 << 17


def to_raw(value: float, unit: float, lo: int = -32768, hi: int = 32767) -> int:
    """`value` in raw units of `unit`, rounded and saturated to [lo, hi]."""
    return max(lo, min(hi, round(value / unit)))


def from_raw(raw: tuple[int, ...], unit: float) -> Vec3:
    """Three raw values scaled by `unit`."""
    return (raw[0] * unit, raw[1] * unit, raw[2] * unit)


def need_size(payload: bytes, size: int, what: str, at_least: bool = False) -> None:
    """Raise GimbalProtocolError unless `payload` has exactly (or at least) `size` bytes."""
    if len(payload) < size if at_least else len(payload) != size:
        raise GimbalProtocolError(f"{what}: payload of {len(payload)} bytes, expected {size}")


# ---------------------------------------------------------------- CONTROL


@dataclass(frozen=True, slots=True)
class AxisControl:
    """One axis of a CONTROL command: mode, flags, speed (deg/s) and angle (deg)."""

    mode: Mode = Mode.NO_CONTROL
    speed_dps: float = 0.0
    angle_deg: float = 0.0
    flags: ModeFlag = ModeFlag.NONE


@dataclass(frozen=True, slots=True)
class Control:
    """A CONTROL command for roll, pitch and yaw."""

    roll: AxisControl = AxisControl()
    pitch: AxisControl = AxisControl()
    yaw: AxisControl = AxisControl()

    @property
    def axes(self) -> tuple[AxisControl, AxisControl, AxisControl]:
        """Roll, pitch, yaw."""
        return (self.roll, self.pitch, self.yaw)

    @classmethod
    def speeds(cls, roll: float, pitch: float, yaw: float, high_res: bool = False) -> Control:
        """SPEED mode on every axis; HIGH_RES_SPEED per axis when asked and the speed fits it."""
        limit = 32767 * HIGH_RES_SPEED_UNIT

        def axis(v: float) -> AxisControl:
            fine = high_res and abs(v) <= limit
            return AxisControl(Mode.SPEED, v, 0.0, ModeFlag.HIGH_RES_SPEED if fine else ModeFlag.NONE)

        return cls(axis(roll), axis(pitch), axis(yaw))

    @classmethod
    def angles(cls, roll: float, pitch: float, yaw: float, speed_dps: float = 0.0) -> Control:
        """ANGLE mode on every axis towards these angles at this nominal speed (0 = board settings)."""
        return cls(*(AxisControl(Mode.ANGLE, speed_dps, a) for a in (roll, pitch, yaw)))

    @classmethod
    def release(cls) -> Control:
        """NO_CONTROL: hand every axis back to the board."""
        return cls()


def _speed_unit(axis: AxisControl) -> float:
    return HIGH_RES_SPEED_UNIT if axis.flags & ModeFlag.HIGH_RES_SPEED else SPEED_UNIT


def build_control(control: Control) -> bytes:
    """The 15-byte per-axis CONTROL payload: MODE[3], then SPEED/ANGLE i16 pairs per axis."""
    modes = bytes((int(a.mode) & 0x0F) | (int(a.flags) & 0xF0) for a in control.axes)
    pairs = b"".join(
        struct.pack("<hh", to_raw(a.speed_dps, _speed_unit(a)), to_raw(a.angle_deg, ANGLE_UNIT))
        for a in control.axes
    )
    return modes + pairs


def parse_control(payload: bytes) -> Control:
    """A CONTROL payload in the per-axis (15-byte) or legacy (13-byte) format."""
    if len(payload) == 15:
        modes = payload[0:3]
        raw = struct.unpack("<6h", payload[3:15])
    elif len(payload) == 13:
        modes = payload[0:1] * 3
        raw = struct.unpack("<6h", payload[1:13])
    else:
        raise GimbalProtocolError(f"CONTROL: payload of {len(payload)} bytes, expected 13 or 15")
    axes = []
    for i in range(3):
        flags = ModeFlag(modes[i] & 0xF0)
        mode_value = modes[i] & 0x0F
        if mode_value not in Mode._value2member_map_:
            raise GimbalProtocolError(f"CONTROL: unknown mode {mode_value} on axis {i}")
        unit = HIGH_RES_SPEED_UNIT if flags & ModeFlag.HIGH_RES_SPEED else SPEED_UNIT
        axes.append(AxisControl(Mode(mode_value), raw[2 * i] * unit, raw[2 * i + 1] * ANGLE_UNIT, flags))
    return Control(*axes)


# ---------------------------------------------------------------- CONTROL_CONFIG


@dataclass(frozen=True, slots=True)
class ControlConfig:
    """CONTROL_CONFIG: board watchdog, per-axis low-pass filters and acceleration limits, NO_CONFIRM."""

    timeout_ms: int = 0
    angle_lpf: tuple[int, int, int] = (0, 0, 0)
    speed_lpf: tuple[int, int, int] = (0, 0, 0)
    rc_lpf: tuple[int, int, int] = (0, 0, 0)
    acc_limit_dps2: tuple[int, int, int] = (0, 0, 0)
    no_confirm: bool = True


def build_control_config(config: ControlConfig) -> bytes:
    """The 41-byte CONTROL_CONFIG payload (port priorities and expo left at 0)."""
    out = bytearray(41)
    struct.pack_into("<H", out, 0, config.timeout_ms)
    for i in range(3):
        struct.pack_into(
            "<BBBHB",
            out,
            7 + 7 * i,
            config.angle_lpf[i],
            config.speed_lpf[i],
            config.rc_lpf[i],
            config.acc_limit_dps2[i],
            0,
        )
    struct.pack_into("<H", out, 29, 1 if config.no_confirm else 0)
    return bytes(out)


def parse_control_config(payload: bytes) -> ControlConfig:
    """A CONTROL_CONFIG payload."""
    need_size(payload, 41, "CONTROL_CONFIG")
    (timeout_ms,) = struct.unpack_from("<H", payload, 0)
    blocks = [struct.unpack_from("<BBBHB", payload, 7 + 7 * i) for i in range(3)]
    (flags,) = struct.unpack_from("<H", payload, 29)
    return ControlConfig(
        timeout_ms=timeout_ms,
        angle_lpf=(blocks[0][0], blocks[1][0], blocks[2][0]),
        speed_lpf=(blocks[0][1], blocks[1][1], blocks[2][1]),
        rc_lpf=(blocks[0][2], blocks[1][2], blocks[2][2]),
        acc_limit_dps2=(blocks[0][3], blocks[1][3], blocks[2][3]),
        no_confirm=bool(flags & 1),
    )


# ---------------------------------------------------------------- BOARD_INFO, CONFIRM, ERROR, MOTORS


@dataclass(frozen=True, slots=True)
class BoardInfo:
    """BOARD_INFO reply: board version x10, firmware (2687 = 2.68b7), features, base firmware."""

    board_ver: int
    firmware: int
    features: int = 0
    base_firmware: int = 0

    @property
    def firmware_str(self) -> str:
        """Firmware as BaseCam writes it, e.g. '2.68b7'."""
        beta = self.firmware % 10
        return f"{self.firmware // 1000}.{self.firmware % 1000 // 10:02d}" + (f"b{beta}" if beta else "")

    @property
    def board_str(self) -> str:
        """Board version, e.g. '3.0'."""
        return f"{self.board_ver // 10}.{self.board_ver % 10}"


def build_board_info_request(cfg: int = 0) -> bytes:
    """BOARD_INFO request: CFG u16."""
    return struct.pack("<H", cfg)


def build_board_info(info: BoardInfo) -> bytes:
    """The 18-byte BOARD_INFO reply."""
    out = bytearray(18)
    struct.pack_into("<BHBH", out, 0, info.board_ver, info.firmware, 0, info.features)
    struct.pack_into("<H", out, 16, info.base_firmware)
    return bytes(out)


def parse_board_info(payload: bytes) -> BoardInfo:
    """A BOARD_INFO reply (18 bytes; base firmware only when present)."""
    need_size(payload, 6, "BOARD_INFO", at_least=True)
    board_ver, firmware, _state, features = struct.unpack_from("<BHBH", payload, 0)
    base = struct.unpack_from("<H", payload, 16)[0] if len(payload) >= 18 else 0
    return BoardInfo(board_ver, firmware, features, base)


@dataclass(frozen=True, slots=True)
class Confirm:
    """CONFIRM from the board: which command it confirms, and optional data."""

    cmd: int
    data: int | None = None


def build_confirm(confirm: Confirm) -> bytes:
    """CONFIRM payload: CMD_ID u8, then DATA as u8 (< 256) or u16."""
    if confirm.data is None:
        return bytes((confirm.cmd,))
    if confirm.data < 256:
        return bytes((confirm.cmd, confirm.data))
    return bytes((confirm.cmd,)) + struct.pack("<H", confirm.data)


def parse_confirm(payload: bytes) -> Confirm:
    """A CONFIRM payload of 1, 2 or 3 bytes."""
    if len(payload) == 1:
        return Confirm(payload[0])
    if len(payload) == 2:
        return Confirm(payload[0], payload[1])
    if len(payload) == 3:
        return Confirm(payload[0], struct.unpack_from("<H", payload, 1)[0])
    raise GimbalProtocolError(f"CONFIRM: payload of {len(payload)} bytes, expected 1 to 3")


class ErrorCode(IntEnum):
    """ERROR codes LookOut names."""

    CMD_SIZE = 1
    WRONG_PARAMS = 2
    UNKNOWN_COMMAND = 6
    WRONG_STATE = 8
    NOT_SUPPORTED = 9


@dataclass(frozen=True, slots=True)
class BoardErrorReply:
    """ERROR from the board: code, data, and the failed command when the board names it."""

    code: int
    data: bytes = b"\0\0\0\0"
    cmd: int | None = None


def build_error(error: BoardErrorReply) -> bytes:
    """ERROR payload: [CMD_ID] ERROR_CODE u8, DATA[4] (CMD_ID only when set)."""
    head = bytes((error.code,)) if error.cmd is None else bytes((error.cmd, error.code))
    return head + error.data[:4].ljust(4, b"\0")


def parse_error(payload: bytes) -> BoardErrorReply:
    """An ERROR payload, told apart by length: 6 bytes name the command first."""
    if len(payload) >= 6:
        return BoardErrorReply(payload[1], bytes(payload[2:6]), payload[0])
    need_size(payload, 1, "ERROR", at_least=True)
    return BoardErrorReply(payload[0], bytes(payload[1:5]).ljust(4, b"\0"))


class MotorsOffMode(IntEnum):
    """MOTORS_OFF mode."""

    NORMAL = 0
    BRAKE = 1
    SAFE_STOP = 2


def build_motors_off(mode: MotorsOffMode = MotorsOffMode.NORMAL) -> bytes:
    """MOTORS_OFF payload: MODE u8."""
    return bytes((int(mode),))


def parse_motors_off(payload: bytes) -> MotorsOffMode:
    """A MOTORS_OFF payload (empty means NORMAL, as older firmware sent it)."""
    if not payload:
        return MotorsOffMode.NORMAL
    if payload[0] not in MotorsOffMode._value2member_map_:
        raise GimbalProtocolError(f"MOTORS_OFF: unknown mode {payload[0]}")
    return MotorsOffMode(payload[0])
