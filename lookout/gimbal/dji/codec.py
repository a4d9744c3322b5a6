"""DJI R SDK frames: 0xAA header, CRC-16 over the header, CRC-32 over the frame, split into CAN frames."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

from lookout.errors import GimbalProtocolError

SOF = 0xAA
HEADER_SIZE = 12  # SOF, ver/length (2), CmdType, ENC, RES (3), SEQ (2), CRC-16 (2)
MIN_FRAME = HEADER_SIZE + 2 + 4  # header, CmdSet, CmdID, CRC-32
MAX_FRAME = 0x3FF  # the length field has 10 bits
CRC_INIT = 0x3AA3
HOST_CAN_ID = 0x223  # the host sends on this CAN id
GIMBAL_CAN_ID = 0x222  # the gimbal answers on this one
CAN_BITRATE = 1_000_000
CAN_DLC = 8
CMD_SET_GIMBAL = 0x0E
REPLY_BIT = 0x20  # CmdType bit 5: this frame is a reply
NEEDS_REPLY = 0x03  # CmdType bits 0-4 = 3: a reply is required after the data is sent
TAKE_OVER = 0x80  # speed control byte bit 7: 1 takes over speed control, 0 releases it
NO_FOCAL = 0x08  # speed control byte bit 3: do not consider the focal length
UNIT = 0.1  # deg and deg/s per raw unit of angles and speeds


class CmdId(IntEnum):
    """Command ids of CmdSet 0x0E (handheld gimbal) LookOut uses."""

    POSITION = 0x00
    SPEED = 0x01
    ANGLES = 0x02


class AngleKind(IntEnum):
    """What an angle query asks for and a reply holds."""

    NOT_READY = 0x00
    ATTITUDE = 0x01
    JOINT = 0x02


def _table(poly: int) -> tuple[int, ...]:
    out = []
    for n in range(256):
        crc = n
        for _ in range(8):
            crc = (crc >> 1) ^ poly if crc & 1 else crc >> 1
        out.append(crc)
    return tuple(out)


_CRC16 = _table(0xA001)  # reflected CRC-16 (0x8005) table
_CRC32 = _table(0xEDB88320)  # reflected CRC-32 (0x04C11DB7) table


def crc16(data: bytes, crc: int = CRC_INIT) -> int:
    """The R SDK header check: reflected CRC-16 from 0x3AA3, no final xor."""
    for byte in data:
        crc = (crc >> 8) ^ _CRC16[(crc ^ byte) & 0xFF]
    return crc


def crc32(data: bytes, crc: int = CRC_INIT) -> int:
    """The R SDK frame check: reflected CRC-32 from 0x3AA3, no final xor."""
    for byte in data:
        crc = (crc >> 8) ^ _CRC32[(crc ^ byte) & 0xFF]
    return crc


@dataclass(frozen=True, slots=True)
class DjiFrame:
    """One R SDK frame: command set and id, data after them, sequence number and CmdType."""

    cmd_set: int
    cmd_id: int
    data: bytes = b""
    seq: int = 0
    cmd_type: int = NEEDS_REPLY
    version: int = 0

    @property
    def is_reply(self) -> bool:
        """True for a reply frame (CmdType bit 5)."""
        return bool(self.cmd_type & REPLY_BIT)


def encode(frame: DjiFrame) -> bytes:
    """The frame's bytes: header with CRC-16, CmdSet, CmdID, data, CRC-32 (all little-endian)."""
    length = MIN_FRAME + len(frame.data)
    if length > MAX_FRAME:
        raise GimbalProtocolError(f"DJI R SDK: {len(frame.data)} data bytes do not fit a frame")
    head = struct.pack(
        "<BHBB3sH",
        SOF,
        length | (frame.version & 0x3F) << 10,
        frame.cmd_type,
        0,
        b"\0\0\0",
        frame.seq & 0xFFFF,
    )
    head += struct.pack("<H", crc16(head))
    body = head + bytes((frame.cmd_set, frame.cmd_id)) + frame.data
    return body + struct.pack("<I", crc32(body))


def decode(data: bytes) -> DjiFrame:
    """One whole frame's bytes, checked; GimbalProtocolError says what is wrong."""
    if len(data) < MIN_FRAME or data[0] != SOF:
        raise GimbalProtocolError(f"DJI R SDK: not a frame ({len(data)} bytes, first {data[:1].hex()})")
    ver_len = struct.unpack_from("<H", data, 1)[0]
    if ver_len & 0x3FF != len(data):
        raise GimbalProtocolError(f"DJI R SDK: length field says {ver_len & 0x3FF}, frame has {len(data)}")
    if struct.unpack_from("<H", data, 10)[0] != crc16(data[:10]):
        raise GimbalProtocolError("DJI R SDK: header CRC-16 mismatch")
    if struct.unpack_from("<I", data, len(data) - 4)[0] != crc32(data[:-4]):
        raise GimbalProtocolError("DJI R SDK: frame CRC-32 mismatch")
    seq = struct.unpack_from("<H", data, 8)[0]
    return DjiFrame(data[12], data[13], bytes(data[14:-4]), seq, data[3], ver_len >> 10)


@dataclass(slots=True)
class ParserStats:
    """What the parser counted."""

    frames: int = 0
    errors: int = 0  # bad headers, lengths and checksums
    skipped: int = 0  # bytes dropped while hunting for a frame start


class DjiParser:
    """Reassembles frames from a byte stream (the CAN frames' data, in order), resyncing after noise."""

    def __init__(self) -> None:
        self.stats = ParserStats()
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[DjiFrame]:
        """Every whole, valid frame that `data` completes; bad ones are counted and skipped."""
        self._buf += data
        out: list[DjiFrame] = []
        while True:
            start = self._buf.find(SOF)
            if start < 0:
                self.stats.skipped += len(self._buf)
                self._buf.clear()
                return out
            if start:
                self.stats.skipped += start
                del self._buf[:start]
            if len(self._buf) < HEADER_SIZE:
                return out
            length = struct.unpack_from("<H", self._buf, 1)[0] & 0x3FF
            if (
                length < MIN_FRAME
                or crc16(bytes(self._buf[:10])) != struct.unpack_from("<H", self._buf, 10)[0]
            ):
                self.stats.errors += 1
                del self._buf[:1]
                continue
            if len(self._buf) < length:
                return out
            raw = bytes(self._buf[:length])
            try:
                frame = decode(raw)
            except GimbalProtocolError:
                self.stats.errors += 1
                del self._buf[:1]
                continue
            del self._buf[:length]
            self.stats.frames += 1
            out.append(frame)

    def reset(self) -> None:
        """Drop a pending partial frame."""
        self._buf.clear()


def can_chunks(data: bytes) -> list[bytes]:
    """A frame's bytes as CAN payloads of at most 8 bytes, in order."""
    return [data[i : i + CAN_DLC] for i in range(0, len(data), CAN_DLC)]


# ---------------------------------------------------------------- CmdSet 0x0E payloads (yaw, roll, pitch)


def _raw(value: float, lo: int, hi: int) -> int:
    return max(lo, min(hi, round(value / UNIT)))


def build_speed(yaw_dps: float, roll_dps: float, pitch_dps: float, take_over: bool = True) -> bytes:
    """Speed control data: yaw, roll, pitch in 0.1 deg/s (int16, +-360 deg/s), control byte."""
    ctrl = NO_FOCAL | (TAKE_OVER if take_over else 0)
    return struct.pack("<hhhB", *(_raw(v, -3600, 3600) for v in (yaw_dps, roll_dps, pitch_dps)), ctrl)


@dataclass(frozen=True, slots=True)
class SpeedControl:
    """A parsed speed control: yaw, roll, pitch (deg/s) and whether it takes over (else releases)."""

    yaw_dps: float
    roll_dps: float
    pitch_dps: float
    take_over: bool


def parse_speed(data: bytes) -> SpeedControl:
    """Speed control data (7 bytes)."""
    if len(data) != 7:
        raise GimbalProtocolError(f"DJI speed control: {len(data)} data bytes, expected 7")
    yaw, roll, pitch, ctrl = struct.unpack("<hhhB", data)
    return SpeedControl(yaw * UNIT, roll * UNIT, pitch * UNIT, bool(ctrl & TAKE_OVER))


def build_position(
    yaw: float, roll: float, pitch: float, absolute: bool = True, time_s: float = 2.0
) -> bytes:
    """Position control data: yaw, roll, pitch in 0.1 deg, control byte (bit 0 absolute), time in 0.1 s."""
    angles = (_raw(yaw, -1800, 1800), _raw(roll, -300, 300), _raw(pitch, -560, 1460))
    return struct.pack("<hhhBB", *angles, 1 if absolute else 0, max(1, min(255, round(time_s * 10))))


@dataclass(frozen=True, slots=True)
class PositionControl:
    """A parsed position control: yaw, roll, pitch (deg), absolute or relative, time to take (s)."""

    yaw: float
    roll: float
    pitch: float
    absolute: bool
    time_s: float


def parse_position(data: bytes) -> PositionControl:
    """Position control data (8 bytes)."""
    if len(data) != 8:
        raise GimbalProtocolError(f"DJI position control: {len(data)} data bytes, expected 8")
    yaw, roll, pitch, ctrl, time_raw = struct.unpack("<hhhBB", data)
    return PositionControl(yaw * UNIT, roll * UNIT, pitch * UNIT, bool(ctrl & 1), time_raw * 0.1)


def build_angle_query(kind: AngleKind) -> bytes:
    """Angle query data: 0x01 attitude, 0x02 joint angles."""
    return bytes((int(kind),))


@dataclass(frozen=True, slots=True)
class Angles:
    """An angle reply: return code, what it holds, yaw, roll, pitch (deg)."""

    code: int
    kind: AngleKind
    yaw: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0


def build_angles(angles: Angles) -> bytes:
    """Angle reply data: return code, data type, yaw, roll, pitch in 0.1 deg."""
    raw = (_raw(a, -32768, 32767) for a in (angles.yaw, angles.roll, angles.pitch))
    return struct.pack("<BBhhh", angles.code, int(angles.kind), *raw)


def parse_angles(data: bytes) -> Angles:
    """Angle reply data (8 bytes)."""
    if len(data) != 8:
        raise GimbalProtocolError(f"DJI angle reply: {len(data)} data bytes, expected 8")
    code, kind, yaw, roll, pitch = struct.unpack("<BBhhh", data)
    if kind not in AngleKind._value2member_map_:
        raise GimbalProtocolError(f"DJI angle reply: unknown data type {kind}")
    return Angles(code, AngleKind(kind), yaw * UNIT, roll * UNIT, pitch * UNIT)
