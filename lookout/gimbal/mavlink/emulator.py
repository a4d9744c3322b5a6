"""A software MAVLink gimbal (device and manager in one), on the SimpleBGC emulator's motion model."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mav

from lookout.gimbal.commands import Control
from lookout.gimbal.emulator import EmulatorConfig, ModelFront
from lookout.gimbal.mavlink import codec as m
from lookout.gimbal.mavlink.codec import MavCodec, Message

RATE_TIMEOUT_MS = 500  # assumed, not from the protocol: how long a rate holds without a new one
DEFAULT_STATUS_HZ = 5.0  # the rate common.xml suggests for GIMBAL_DEVICE_ATTITUDE_STATUS


@dataclass(frozen=True, slots=True)
class RateSetpoint:
    """One GIMBAL_MANAGER_SET_PITCHYAW the gimbal took, in LookOut's signs (deg/s)."""

    t: float
    pitch_dps: float
    yaw_dps: float
    sender: tuple[int, int]


@dataclass(slots=True)
class MavStats:
    """What the emulated gimbal counted."""

    messages: int = 0
    host_heartbeats: int = 0
    ignored_rates: int = 0  # SET_PITCHYAW from a component not in control


class MavlinkEmulator(ModelFront):
    """A MAVLink gimbal advanced by `step(dt)`: feed it MAVLink bytes (or datagrams), read its packets.

    It sends HEARTBEAT (MAV_TYPE_GIMBAL, component 154) at 1 Hz and GIMBAL_DEVICE_ATTITUDE_STATUS at
    5 Hz or what SET_MESSAGE_INTERVAL asked; it takes rates only from the component in primary control
    (DO_GIMBAL_MANAGER_CONFIGURE) and hands the axes back when control is released.
    """

    def __init__(self, config: EmulatorConfig | None = None, log_size: int = 20000) -> None:
        super().__init__(config, RATE_TIMEOUT_MS)
        self.codec = MavCodec(system=m.OWN_SYSTEM, component=m.GIMBAL_COMPONENT)
        self.rates: deque[RateSetpoint] = deque(maxlen=log_size)
        self.received: deque[tuple[float, Message]] = deque(maxlen=log_size)
        self.stats = MavStats()
        self.controller: tuple[int, int] | None = None
        self.status_period_s = 1.0 / DEFAULT_STATUS_HZ
        self._next_status = 0.0
        self._next_heartbeat = 0.0
        self._out: list[bytes] = []

    def feed(self, data: bytes, datagram: bool = False) -> None:
        """MAVLink from the host: a byte stream (serial) or one whole datagram (UDP)."""
        for msg in self.codec.parse(data, datagram):
            self.stats.messages += 1
            self.received.append((self.t, msg))
            self._handle(msg)

    def read(self) -> bytes:
        """Every byte the gimbal sent since the last read."""
        return b"".join(self.read_packets())

    def read_packets(self) -> list[bytes]:
        """Every packet the gimbal sent since the last read, one per datagram."""
        out, self._out = self._out, []
        return out

    def step(self, dt: float) -> None:
        """Advance the gimbal by `dt` seconds and send what is due."""
        super().step(dt)
        if self.t >= self._next_heartbeat:
            self._next_heartbeat = self.t + m.HEARTBEAT_PERIOD_S
            self._out.append(self.codec.heartbeat(gimbal=True))
        if self.t >= self._next_status:
            self._next_status = max(self._next_status + self.status_period_s, self.t)
            camera = self.model.realtime().imu_angles
            self._out.append(m.attitude_status(self.codec, self.t, camera, self.model.joint_angles[2]))

    # ------------------------------------------------------------ messages

    def _handle(self, msg: Message) -> None:
        kind = msg.get_type()
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind == "HEARTBEAT":
            self.stats.host_heartbeats += 1
        elif kind == "GIMBAL_MANAGER_SET_PITCHYAW" and self._for_me(msg):
            self._rates(msg, sender)
        elif kind == "COMMAND_LONG" and self._for_me(msg):
            self._ack(msg, sender, self._command(msg, sender))

    def _for_me(self, msg: Message) -> bool:
        return msg.target_system in (0, self.codec.mav.srcSystem) and msg.target_component in (
            0,
            self.codec.mav.srcComponent,
        )

    def _rates(self, msg: Message, sender: tuple[int, int]) -> None:
        if self.controller != sender:
            self.stats.ignored_rates += 1
            return
        _, pitch, yaw = m.from_wire_rates(msg.pitch_rate, msg.yaw_rate)
        self.rates.append(RateSetpoint(self.t, pitch, yaw, sender))
        self.model.apply(Control.speeds(0.0, pitch, yaw))

    def _command(self, msg: Message, sender: tuple[int, int]) -> int:
        if msg.command == m.CONFIGURE:
            sysid, compid = round(msg.param1), round(msg.param2)
            if sysid == m.RELEASE_CONTROL:
                if self.controller == sender:
                    self.controller = None
                    self.model.apply(Control.release())
            elif sysid > 0:
                self.controller = (sysid, compid)
            elif sysid == 0:
                self.controller = None
                self.model.apply(Control.release())
            return int(mav.MAV_RESULT_ACCEPTED)
        if msg.command == m.SET_MESSAGE_INTERVAL and round(msg.param1) == m.ATTITUDE_STATUS_ID:
            interval_us = msg.param2
            if interval_us > 0 and math.isfinite(interval_us):
                self.status_period_s = max(0.001, interval_us / 1e6)
                self._next_status = self.t
            return int(mav.MAV_RESULT_ACCEPTED)
        return int(mav.MAV_RESULT_UNSUPPORTED)

    def _ack(self, msg: Message, sender: tuple[int, int], result: int) -> None:
        ack = mav.MAVLink_command_ack_message(msg.command, result, 0, 0, sender[0], sender[1])
        self._out.append(self.codec.pack(ack))
