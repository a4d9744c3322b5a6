"""The MAVLink gimbal protocol v2 driver: rate setpoints to the gimbal manager, attitude status back.

Over UDP (`udp:HOST:PORT` listens, as a GCS does; `udpout:HOST:PORT` sends to a gimbal listening there)
or serial (`/dev/ttyUSB0` or `serial:/dev/ttyUSB0`, at gimbal.baud).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from dataclasses import dataclass
from typing import cast

import serial
import serial_asyncio

from lookout.errors import GimbalConnectionError, GimbalTimeoutError
from lookout.gimbal.driver_config import DriverConfig, event_text
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.link import DriverStreams, reconnect
from lookout.gimbal.mavlink import codec as m
from lookout.gimbal.mavlink.codec import Attitude, MavCodec, Message
from lookout.gimbal.safety import ControlCore
from lookout.gimbal.ticker import TickStats
from lookout.runtime.clock import Clock, MonotonicClock

log = logging.getLogger(__name__)

OPEN_TIMEOUT_S = 1.0
LINK_TIMEOUT_S = 3.0  # nothing heard for this long (three missed heartbeats): the link is down
FORMS = "udp:HOST:PORT (listen), udpout:HOST:PORT (send to) or a serial device (/dev/ttyUSB0)"


@dataclass(frozen=True, slots=True)
class Endpoint:
    """Where the gimbal is: kind 'udp' (we listen), 'udpout' (it listens) or 'serial'."""

    kind: str
    host: str = ""
    port: int = 0
    path: str = ""


def parse_address(address: str) -> Endpoint:
    """The endpoint for `udp:127.0.0.1:14550`, `udpout:192.168.1.10:14550`, `serial:PATH` or a bare PATH."""
    kind, sep, rest = address.partition(":")
    if kind in ("udp", "udpin", "udpout"):
        host, _, port = rest.rpartition(":")
        if not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise GimbalConnectionError(f"MAVLink: address {address!r}: expected {FORMS}")
        return Endpoint("udpout" if kind == "udpout" else "udp", host, int(port))
    path = rest if kind == "serial" and sep else address
    if not path.startswith("/"):
        raise GimbalConnectionError(f"MAVLink: address {address!r}: expected {FORMS}")
    return Endpoint("serial", path=path)


class _Link(asyncio.Protocol, asyncio.DatagramProtocol):
    def __init__(self, owner: MavlinkGimbal) -> None:
        self.owner = owner
        self.lost = asyncio.Event()

    def data_received(self, data: bytes) -> None:
        self.owner._on_data(data, None)

    def datagram_received(self, data: bytes, addr: tuple[str | int, int]) -> None:
        self.owner._on_data(data, addr)

    def error_received(self, exc: Exception) -> None:
        log.debug("MAVLink UDP: %s", exc)  # e.g. ECONNREFUSED: nobody listens there yet

    def connection_lost(self, exc: Exception | None) -> None:
        self.lost.set()


class MavlinkGimbal(DriverStreams):
    """A MAVLink gimbal (protocol v2) behind the Gimbal interface; axes and signs as in DriverConfig.

    Each control tick sends GIMBAL_MANAGER_SET_PITCHYAW with rates only (LookOut's roll speed is not sent:
    the message has none and the gimbal keeps the horizon); telemetry is GIMBAL_DEVICE_ATTITUDE_STATUS,
    requested at telemetry_hz with SET_MESSAGE_INTERVAL; control is taken and given back with
    DO_GIMBAL_MANAGER_CONFIGURE; a HEARTBEAT goes out every second.
    """

    def __init__(
        self,
        address: str,
        config: DriverConfig | None = None,
        clock: Clock | None = None,
        link_timeout_s: float = LINK_TIMEOUT_S,
    ) -> None:
        self.address = address
        self.endpoint = parse_address(address)
        self.config = config or DriverConfig(control_hz=50.0)
        self.clock: Clock = clock or MonotonicClock()
        super().__init__(self.clock)
        self.link_timeout_s = link_timeout_s
        self.codec = MavCodec()
        self.core = ControlCore(self.config.limits, self.config.watchdog_s, self.config.telemetry_timeout_s)
        self.wire_stats = TickStats(1.0 / self.config.control_hz)  # when each rate setpoint went out
        self.device: tuple[int, int] | None = None  # who sends the attitude status
        self.manager: tuple[int, int] | None = None  # who takes the setpoints (GIMBAL_MANAGER_STATUS)
        self.heard: set[tuple[int, int, int]] = set()  # (sysid, compid, MAV_TYPE) of every heartbeat
        self._attitude: Attitude | None = None
        self._answered = asyncio.Event()
        self._transport: asyncio.BaseTransport | None = None
        self._link: _Link | None = None
        self._peer: tuple[str | int, int] | None = None
        self._last_heard = -math.inf
        self._silent = False
        self._released = False
        self._in_control = False
        self._closing = False
        self._connecting = False
        self._tasks: list[asyncio.Task[None]] = []

    # ------------------------------------------------------------ Gimbal interface

    async def open(self, start_control: bool = True) -> None:
        """Open the link, wait for the first attitude status, take control and start the loops."""
        self._closing = False
        loop = asyncio.get_running_loop()
        await self._connect()
        self._emit("connected", f"MAVLink gimbal {self._who()} answering on {self.address}")
        self._tasks = [loop.create_task(self._heartbeats(), name="mavlink-heartbeat")]
        if self.endpoint.kind == "serial":
            self._tasks.append(loop.create_task(self._supervise(), name="mavlink-supervisor"))
        if start_control:
            self._take_control()
            self._tasks.append(loop.create_task(self._control_loop(), name="mavlink-control"))

    def set_speed(self, command: SpeedCommand) -> None:
        """Request camera speeds; the control loop sends them (clamped) until they go stale."""
        self.core.request(command, self.clock.now())

    def release(self, released: bool = True) -> None:
        """Give control back to the gimbal (zero rate, then release; no more setpoints) or take it again."""
        if released and not self._released:
            self._safe_stop()
        elif not released and self._released:
            self._take_control()
        self._released = released

    async def close(self) -> None:
        """Stop the loops, send zero rate, then release control, then close the link."""
        self._closing = True
        for task in self._tasks:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self._tasks = []
        self._safe_stop()
        await self._disconnect()
        self._close_streams()

    # ------------------------------------------------------------ extras

    async def attitude(self) -> Attitude:
        """The newest attitude status (LookOut's axes, before axis_signs)."""
        if self._attitude is None:
            await self._first_status()
        assert self._attitude is not None
        return self._attitude

    @property
    def connected(self) -> bool:
        """True while the link is open and the gimbal has not fallen silent."""
        return self._transport is not None and not self._silent

    # ------------------------------------------------------------ control

    async def _control_loop(self) -> None:
        period, s = 1.0 / self.config.control_hz, self.config.signs
        try:
            while True:
                now = self.clock.now()
                self._check_silence(now)
                decision = self.core.tick(now, self._latest)
                for kind in decision.events:
                    self._emit(kind, event_text(kind, self.config))
                target = None if self._released else self.manager
                if target is not None and self._send(self.codec.set_rates(target, decision.speeds, s)):
                    self.wire_stats.record(time.perf_counter())
                await self.clock.sleep(max(0.0, now + period - self.clock.now()))
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # the loop died: the gimbal must not keep turning
            self._safe_stop()
            self._emit("fatal", f"gimbal stopped and released: MAVLink control loop failed: {exc}", True)

    async def _heartbeats(self) -> None:
        while True:
            self._send(self.codec.heartbeat())
            await self.clock.sleep(m.HEARTBEAT_PERIOD_S)

    def _take_control(self) -> None:
        if self.manager is not None:
            self._send(self.codec.configure(self.manager, take=True))
            self._in_control = True

    def _safe_stop(self) -> None:
        """Zero rate, then release: on every exit and fault (best effort; the link may be gone)."""
        if self.manager is None or not self._in_control:
            return
        self._send(self.codec.set_rates(self.manager, (0.0, 0.0, 0.0), self.config.signs))
        self._send(self.codec.configure(self.manager, take=False))
        self._in_control = False

    def _check_silence(self, now: float) -> None:
        if not self._silent and now - self._last_heard > self.link_timeout_s:
            self._silent = True
            self._emit(
                "disconnected",
                f"MAVLink: nothing from gimbal {self._who()} on {self.address} for"
                f" {self.link_timeout_s:g} s; sending zero rate and waiting for it",
            )

    # ------------------------------------------------------------ link

    async def _connect(self) -> None:
        loop = asyncio.get_running_loop()
        ep = self.endpoint
        try:
            if ep.kind == "serial":
                transport, link = await serial_asyncio.create_serial_connection(
                    loop, lambda: _Link(self), ep.path, baudrate=self.config.baud
                )
            elif ep.kind == "udp":
                transport, link = await loop.create_datagram_endpoint(
                    lambda: _Link(self), local_addr=(ep.host, ep.port)
                )
            else:
                transport, link = await loop.create_datagram_endpoint(
                    lambda: _Link(self), remote_addr=(ep.host, ep.port)
                )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise GimbalConnectionError(f"MAVLink: cannot open {self.address}: {exc}") from exc
        self._transport, self._link = transport, link
        self._connecting = True
        try:
            await self._first_status()
        except BaseException:
            await self._disconnect()
            raise
        finally:
            self._connecting = False
        self._silent = False
        assert self.device is not None
        self._send(self.codec.message_interval(self.device, self.config.telemetry_hz))

    async def _first_status(self) -> None:
        self._answered.clear()
        self._attitude = None
        end = self.clock.now() + OPEN_TIMEOUT_S
        while not self._answered.is_set():
            self._send(self.codec.heartbeat())  # a gimbal listening on udpout learns where we are
            left = end - self.clock.now()
            if left <= 0:
                raise GimbalTimeoutError(self._no_status())
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._answered.wait(), min(0.2, left))

    def _no_status(self) -> str:
        where = f"MAVLink on {self.address}: no {m.ATTITUDE_STATUS} within {OPEN_TIMEOUT_S:g} s"
        if self.heard:
            ids = ", ".join(f"{s}/{c} (MAV_TYPE {t})" for s, c, t in sorted(self.heard))
            return f"{where}, only HEARTBEAT from {ids}: does the gimbal speak gimbal protocol v2?"
        if self.codec.bad_data:
            bad = self.codec.bad_data
            return f"{where}, only {bad} packets that were not MAVLink 2: wrong baud rate, or MAVLink 1?"
        if self.endpoint.kind == "udp":
            return f"{where}: is the gimbal (or the autopilot or router before it) sending MAVLink 2 here?"
        return f"{where}: is the gimbal on, wired and speaking MAVLink 2?"

    async def _supervise(self) -> None:
        """Serial only: the device went away; reconnect with backoff, resume from zero in control."""
        while not self._closing:
            assert self._link is not None
            await self._link.lost.wait()
            if self._is_closing():
                return
            await self._disconnect()
            self._emit("disconnected", f"MAVLink: link lost on {self.address}; reconnecting")
            if not await reconnect(self._connect, self.config, self.clock, self.address, self._is_closing):
                return
            self._resume("reconnected")

    def _is_closing(self) -> bool:
        return self._closing

    def _resume(self, kind: str) -> None:
        self.core.reset()
        if not self._released:
            self._take_control()
        self._emit(kind, f"MAVLink gimbal {self._who()} answering again on {self.address}")

    async def _disconnect(self) -> None:
        transport, link = self._transport, self._link
        self._transport = None
        if transport is not None:
            transport.close()
            if link is not None:
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(link.lost.wait(), 1.0)  # what was queued is flushed

    def _send(self, data: bytes) -> bool:
        transport = self._transport
        if transport is None or transport.is_closing():
            return False
        kind = self.endpoint.kind
        if kind == "serial":
            cast(asyncio.WriteTransport, transport).write(data)
        elif kind == "udpout":
            cast(asyncio.DatagramTransport, transport).sendto(data)
        elif self._peer is None:
            return False  # nobody has spoken to this port yet
        else:
            cast(asyncio.DatagramTransport, transport).sendto(data, self._peer)
        return True

    def _on_data(self, data: bytes, addr: tuple[str | int, int] | None) -> None:
        bad = self.codec.bad_data
        for msg in self.codec.parse(data, datagram=addr is not None):
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            if sender == (self.codec.mav.srcSystem, self.codec.mav.srcComponent):
                continue  # our own packets, echoed by a router
            if addr is not None and (self.device is None or sender == self.device):
                self._peer = addr  # replies go where the gimbal's packets come from
            self._on_message(msg, sender)
        if self.codec.bad_data > bad:
            self._events.emit_rate_limited(
                "link_errors", f"MAVLink link errors: {self.codec.bad_data} bad packets so far"
            )

    def _on_message(self, msg: Message, sender: tuple[int, int]) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heard.add((sender[0], sender[1], int(msg.type)))
        elif kind == "GIMBAL_MANAGER_STATUS" and sender[0] == (self.device or sender)[0]:
            if sender != self.manager:
                self.manager = sender  # e.g. the autopilot in front of the gimbal device
                if self._in_control:
                    self._take_control()
        elif kind == "COMMAND_ACK" and msg.command == m.CONFIGURE and msg.result != 0:
            self._events.emit_rate_limited(
                "board_error",
                f"MAVLink gimbal {self._who()} refused DO_GIMBAL_MANAGER_CONFIGURE (MAV_RESULT"
                f" {msg.result}): another component may hold control",
            )
        elif kind == m.ATTITUDE_STATUS:
            self._on_status(msg, sender)
        if sender == self.device or sender == self.manager:
            self._last_heard = self.clock.now()

    def _on_status(self, msg: Message, sender: tuple[int, int]) -> None:
        if self.device is None:
            self.device = sender
            self.manager = self.manager or sender
        elif sender != self.device:
            return  # another gimbal on the same link
        try:
            att = m.continuous(m.parse_attitude(msg), self._attitude)
        except ValueError as exc:
            self._events.emit_rate_limited("link_errors", f"gimbal sent a malformed status: {exc}")
            return
        self._attitude = att
        self._answered.set()
        if self._silent and not self._connecting:
            self._silent = False
            self._send(self.codec.message_interval(sender, self.config.telemetry_hz))
            self._resume("reconnected")
        s = self.config.signs
        sample = Telemetry(
            t=self.clock.now(),
            imu_angles=(att.camera[0] * s[0], att.camera[1] * s[1], att.camera[2] * s[2]),
            joint_angles=(att.joint[0] * s[0], att.joint[1] * s[1], att.joint[2] * s[2]),
            gyro=(att.rates[0] * s[0], att.rates[1] * s[1], att.rates[2] * s[2]),
        )
        self._publish(sample)

    # ------------------------------------------------------------ events

    def _who(self) -> str:
        return f"{self.device[0]}/{self.device[1]}" if self.device else "(none yet)"

    def __repr__(self) -> str:
        return f"MavlinkGimbal({self.address!r})"
