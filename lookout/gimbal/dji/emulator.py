"""A software DJI RS on an slcan adapter: R SDK over CAN, on the SimpleBGC emulator's motion model."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from lookout.errors import GimbalProtocolError
from lookout.gimbal.commands import Control
from lookout.gimbal.dji import codec as d
from lookout.gimbal.dji.codec import AngleKind, CmdId, DjiFrame
from lookout.gimbal.emulator import EmulatorConfig, ModelFront

SLCAN_BITRATE_1M = "S8"  # the slcan command that sets 1 Mbit/s
BOARD_TIMEOUT_MS = 500  # assumed, not from DJI: how long a taken-over speed holds without a new one


@dataclass(slots=True)
class DjiStats:
    """What the emulated gimbal counted."""

    can_frames: int = 0
    bad_lines: int = 0  # slcan lines it could not read


class DjiEmulator(ModelFront):
    """A DJI RS behind an slcan adapter, advanced by `step(dt)`: feed it slcan text, read its replies.

    Axes are the SimpleBGC emulator's (roll, pitch, yaw), driven through `Emulator.apply`; the
    adapter passes CAN only once opened (`O`) at 1 Mbit/s (`S8`), as on a real bus.
    """

    def __init__(self, config: EmulatorConfig | None = None, log_size: int = 20000) -> None:
        super().__init__(config, BOARD_TIMEOUT_MS)
        self.speeds: deque[tuple[float, d.SpeedControl]] = deque(maxlen=log_size)
        self.frames: deque[tuple[float, DjiFrame]] = deque(maxlen=log_size)
        self.stats = DjiStats()
        self.parser = d.DjiParser()
        self.bitrate = ""
        self.is_open = False
        self.taken_over = False
        self._line = bytearray()
        self._out = bytearray()

    def read(self) -> bytes:
        """Every slcan byte the adapter sent since the last read."""
        out = bytes(self._out)
        self._out.clear()
        return out

    def feed(self, data: bytes) -> None:
        """slcan text from the host: adapter commands and frames to put on the bus."""
        self._line += data
        while (end := self._line.find(b"\r")) >= 0:
            line = bytes(self._line[:end])
            del self._line[: end + 1]
            self._command(line.decode("ascii", "replace"))

    # ------------------------------------------------------------ adapter

    def _command(self, line: str) -> None:
        if not line:
            self._out += b"\r"
        elif line[0] == "S":
            self.bitrate = line
            self._out += b"\r"
        elif line[0] in "OL":
            self.is_open = True
            self._out += b"\r"
        elif line[0] == "C":
            self.is_open = False
            self._out += b"\r"
        elif line[0] == "V":
            self._out += b"V1013\r"
        elif line[0] == "t" and self.is_open:
            self._can(line)
        else:
            self.stats.bad_lines += 1
            self._out += b"\a"

    def _can(self, line: str) -> None:
        try:
            can_id, dlc = int(line[1:4], 16), int(line[4])
            data = bytes.fromhex(line[5 : 5 + 2 * dlc])
        except ValueError:
            self.stats.bad_lines += 1
            self._out += b"\a"
            return
        self._out += b"z\r"
        if can_id != d.HOST_CAN_ID or self.bitrate != SLCAN_BITRATE_1M or len(data) != dlc:
            return  # another node's frame, or at the wrong bit rate: the gimbal hears nothing
        self.stats.can_frames += 1
        for frame in self.parser.feed(data):
            self.frames.append((self.t, frame))
            self._handle(frame)

    def _send(self, request: DjiFrame, data: bytes) -> None:
        reply = DjiFrame(request.cmd_set, request.cmd_id, data, request.seq, d.REPLY_BIT)
        for chunk in d.can_chunks(d.encode(reply)):
            self._out += f"t{d.GIMBAL_CAN_ID:03X}{len(chunk)}{chunk.hex().upper()}\r".encode()

    # ------------------------------------------------------------ gimbal

    def _handle(self, frame: DjiFrame) -> None:
        if frame.is_reply or frame.cmd_set != d.CMD_SET_GIMBAL:
            return
        try:
            if frame.cmd_id == CmdId.SPEED:
                self._speed(d.parse_speed(frame.data))
                self._send(frame, b"\x00")
            elif frame.cmd_id == CmdId.POSITION:
                self._position(d.parse_position(frame.data))
                self._send(frame, b"\x00")
            elif frame.cmd_id == CmdId.ANGLES:
                self._send(frame, d.build_angles(self._angles(frame.data)))
            else:
                self._send(frame, b"\xff")  # undefined
        except GimbalProtocolError:
            self._send(frame, b"\x01")  # parse error

    def _speed(self, speed: d.SpeedControl) -> None:
        self.speeds.append((self.t, speed))
        self.taken_over = speed.take_over
        if speed.take_over:
            self.model.apply(Control.speeds(speed.roll_dps, speed.pitch_dps, speed.yaw_dps))
        else:
            self.model.apply(Control.release())

    def _position(self, pos: d.PositionControl) -> None:
        roll, pitch, yaw = self.model.joint_angles
        target = (
            (pos.roll, pos.pitch, pos.yaw)
            if pos.absolute
            else (roll + pos.roll, pitch + pos.pitch, yaw + pos.yaw)
        )
        far = max(abs(a - b) for a, b in zip(target, (roll, pitch, yaw), strict=True))
        self.model.apply(Control.angles(*target, speed_dps=max(1.0, far / max(0.1, pos.time_s))))

    def _angles(self, data: bytes) -> d.Angles:
        if len(data) != 1 or data[0] not in (AngleKind.ATTITUDE, AngleKind.JOINT):
            raise GimbalProtocolError(f"DJI angle query: {data.hex()}")
        if data[0] == AngleKind.ATTITUDE:
            roll, pitch, yaw = self.model.realtime().imu_angles
            return d.Angles(0, AngleKind.ATTITUDE, yaw, roll, pitch)
        roll, pitch, yaw = self.model.joint_angles
        return d.Angles(0, AngleKind.JOINT, yaw, roll, pitch)
