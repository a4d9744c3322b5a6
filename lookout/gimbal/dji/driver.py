"""The DJI R SDK driver: speed control over CAN (python-can: slcan or SocketCAN), polled angles."""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import threading
import time
from concurrent.futures import Future
from typing import Any

import can

from lookout.errors import GimbalConnectionError, GimbalProtocolError, GimbalTimeoutError
from lookout.gimbal.dji import codec as d
from lookout.gimbal.dji.codec import AngleKind, CmdId, DjiFrame
from lookout.gimbal.driver_config import DriverConfig, event_text
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.link import DriverStreams, OrderedWriter, reconnect
from lookout.gimbal.safety import ControlCore
from lookout.gimbal.ticker import TickStats
from lookout.runtime.clock import Clock, MonotonicClock

log = logging.getLogger(__name__)

OPEN_TIMEOUT_S = 1.0
SEND_TIMEOUT_S = 0.2  # how long one CAN frame may wait for the adapter (a loaded host needs slack)
NO_REPLY = (
    f"no reply on CAN id 0x{d.GIMBAL_CAN_ID:03X} within {OPEN_TIMEOUT_S:g} s:"
    f" is the gimbal on and the adapter at {d.CAN_BITRATE // 1_000_000} Mbit/s?"
)


def open_bus(address: str, slcan_settle_s: float = 0.1) -> can.BusABC:
    """A python-can bus for `slcan:/dev/ttyACM0` (a bare device path means slcan) or `socketcan:can0`."""
    kind, _, channel = address.partition(":") if ":" in address else ("slcan", "", address)
    if not channel:
        raise GimbalConnectionError(f"DJI R SDK: address {address!r} names no device")
    kwargs: dict[str, Any]
    if kind == "slcan":
        kwargs = {"bitrate": d.CAN_BITRATE, "sleep_after_open": slcan_settle_s}
    elif kind == "socketcan":
        kwargs = {}  # the bit rate is the interface's: `ip link set can0 type can bitrate 1000000`
    else:
        raise GimbalConnectionError(
            f"DJI R SDK: address {address!r}: expected slcan:/dev/ttyACM0 or socketcan:can0"
        )
    try:
        return can.Bus(interface=kind, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError) as exc:
        raise GimbalConnectionError(f"DJI R SDK: cannot open {address}: {exc}") from exc


class DjiGimbal(DriverStreams):
    """A DJI RS (R SDK over CAN) behind the Gimbal interface; axes and signs as in DriverConfig.

    The control loop is an asyncio task at `control_hz`: each tick sends the watchdog-checked, shaped
    speeds (taking over speed control) and asks for one of attitude and joint angles in turn.
    """

    def __init__(
        self,
        address: str,
        config: DriverConfig | None = None,
        clock: Clock | None = None,
        slcan_settle_s: float = 0.1,
    ) -> None:
        self.address = address
        self.config = config or DriverConfig(control_hz=50.0)
        self.clock: Clock = clock or MonotonicClock()
        super().__init__(self.clock)
        self.slcan_settle_s = slcan_settle_s
        self.parser = d.DjiParser()
        self.core = ControlCore(self.config.limits, self.config.watchdog_s, self.config.telemetry_timeout_s)
        self.line_errors = 0  # CAN lines python-can could not read (noise)
        self._bus: can.BusABC | None = None
        self._reader: threading.Thread | None = None
        self._stop = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._control: asyncio.Task[None] | None = None
        self.wire_stats = TickStats(1.0 / self.config.control_hz)  # when each speed control went out
        self._writer = OrderedWriter("dji-can-writer")  # bus.send blocks: never on the event loop
        self._attitude: d.Angles | None = None
        self._joint: d.Angles | None = None
        self._answered = asyncio.Event()
        self._seq = 0
        self._released = False
        self._taken = False
        self._reconnect: asyncio.Task[None] | None = None
        self._closing = False

    # ------------------------------------------------------------ Gimbal interface

    async def open(self, start_control: bool = True) -> None:
        """Open the bus, wait for the gimbal's first angles, then start the control loop and reconnects."""
        self._loop = asyncio.get_running_loop()
        self._closing = False
        await self._connect()
        self._emit("connected", f"DJI R SDK gimbal answering on {self.address}")
        if start_control:
            self._control = self._loop.create_task(self._control_loop(), name="dji-control")

    def set_speed(self, command: SpeedCommand) -> None:
        """Request camera speeds; the control loop sends them (clamped) until they go stale."""
        self.core.request(command, self.clock.now())

    def release(self, released: bool = True) -> None:
        """Hand speed control back to the gimbal (each tick releases) or take it again."""
        self._released = released

    async def close(self) -> None:
        """Stop the control loop, send zero speed, then release speed control, then close the bus."""
        self._closing = True
        if self._reconnect is not None:
            self._reconnect.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._reconnect
            self._reconnect = None
        if self._control is not None:
            self._control.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._control
            self._control = None
        await self._safe_stop()
        await self._shutdown_bus()
        self._writer.shutdown()
        self._close_streams()

    # ------------------------------------------------------------ extras

    async def angles(self) -> tuple[d.Angles, d.Angles]:
        """Ask for attitude and joint angles (gimbal order and signs: yaw, roll, pitch)."""
        await self._first_angles()
        assert self._attitude is not None
        assert self._joint is not None
        return self._attitude, self._joint

    @property
    def connected(self) -> bool:
        """True while the bus is open."""
        return self._bus is not None

    # ------------------------------------------------------------ control

    async def _first_angles(self) -> None:
        self._attitude = self._joint = None
        self._answered.clear()
        end = self.clock.now() + OPEN_TIMEOUT_S
        while not self._answered.is_set():
            for kind in (AngleKind.ATTITUDE, AngleKind.JOINT):
                self._send(CmdId.ANGLES, d.build_angle_query(kind))
            left = end - self.clock.now()
            if left <= 0:
                raise GimbalTimeoutError(f"DJI R SDK on {self.address}: {NO_REPLY}")
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._answered.wait(), min(0.2, left))

    async def _control_loop(self) -> None:
        period = 1.0 / self.config.control_hz
        ask = AngleKind.ATTITUDE
        try:
            while True:
                now = self.clock.now()
                decision = self.core.tick(now, self._latest)
                for kind in decision.events:
                    self._emit(kind, event_text(kind, self.config))
                self._send_speeds(decision.speeds, take_over=not self._released)
                self._send(CmdId.ANGLES, d.build_angle_query(ask))
                ask = AngleKind.JOINT if ask == AngleKind.ATTITUDE else AngleKind.ATTITUDE
                await self.clock.sleep(max(0.0, now + period - self.clock.now()))
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # the loop died: the gimbal must not keep turning
            await self._safe_stop()
            self._emit("fatal", f"gimbal stopped and released: DJI control loop failed: {exc}", fatal=True)

    def _send_speeds(self, speeds: tuple[float, float, float], take_over: bool) -> None:
        s = self.config.signs
        roll, pitch, yaw = (v * sign for v, sign in zip(speeds, s, strict=True))
        if take_over or self._taken:
            self._taken = take_over
            self._send(CmdId.SPEED, d.build_speed(yaw, roll, pitch, take_over), timed=True)

    async def _safe_stop(self) -> None:
        """Zero speed, then release: on every exit and fault (best effort; the bus may be gone)."""
        if self._bus is None:
            return
        self._taken = False
        for take_over in (True, False):  # waits for each: they go out after everything queued before
            raw = self._frame(CmdId.SPEED, d.build_speed(0.0, 0.0, 0.0, take_over))
            self._sent(await self._writer.run(functools.partial(self._send_now, raw)))

    # ------------------------------------------------------------ wire

    def _frame(self, cmd_id: int, data: bytes) -> bytes:
        self._seq = (self._seq + 1) & 0xFFFF
        return d.encode(DjiFrame(d.CMD_SET_GIMBAL, cmd_id, data, self._seq))

    def _send(self, cmd_id: int, data: bytes, timed: bool = False) -> bool:
        """Queue one R SDK frame for the writer thread (bus.send blocks); False if it cannot go."""
        loop = self._loop
        if self._bus is None or loop is None:
            return False
        raw = self._frame(cmd_id, data)
        future = self._writer.submit(lambda: self._send_now(raw, timed))
        if future is None:
            return False  # the adapter is that far behind: the next tick sends fresh speeds
        future.add_done_callback(functools.partial(self._report, loop))
        return True

    def _report(self, loop: asyncio.AbstractEventLoop, future: Future[str | None]) -> None:
        with contextlib.suppress(RuntimeError):  # the loop closed under us
            loop.call_soon_threadsafe(self._sent, future.result())

    def _sent(self, error: str | None) -> None:
        if error is not None:
            self._events.emit_rate_limited(
                "link_write_failed", f"DJI R SDK: cannot send on {self.address}: {error}"
            )

    def _send_now(self, raw: bytes, timed: bool = False) -> str | None:
        """On the writer thread: the frame as 8-byte CAN frames; what went wrong, or None."""
        bus = self._bus
        if bus is None:
            return "the bus is closed"
        try:
            for chunk in d.can_chunks(raw):
                bus.send(
                    can.Message(arbitration_id=d.HOST_CAN_ID, data=chunk, is_extended_id=False),
                    timeout=SEND_TIMEOUT_S,
                )
        except (can.CanError, OSError) as exc:
            return f"{exc}" + (f" ({exc.__cause__})" if exc.__cause__ else "")
        if timed:
            self.wire_stats.record(time.perf_counter())
        return None

    def _read_loop(self) -> None:
        bus, loop = self._bus, self._loop
        assert bus is not None
        assert loop is not None
        while not self._stop.is_set():
            try:
                msg = bus.recv(0.05)
            except (ValueError, IndexError, UnicodeDecodeError):
                self.line_errors += 1  # a line the adapter's text protocol does not allow: noise
                continue
            except (can.CanError, OSError) as exc:
                if isinstance(exc.__cause__, ValueError):  # e.g. bytes that are not ASCII: noise
                    self.line_errors += 1
                    self._drop_partial_line(bus)
                    continue
                if not self._stop.is_set():
                    loop.call_soon_threadsafe(self._lost, str(exc))
                return
            if msg is None or msg.arbitration_id != d.GIMBAL_CAN_ID or msg.is_remote_frame:
                continue
            with contextlib.suppress(RuntimeError):  # the loop closed under us
                loop.call_soon_threadsafe(self._on_can, bytes(msg.data))

    @staticmethod
    def _drop_partial_line(bus: can.BusABC) -> None:
        """slcan keeps an undecodable line and fails on it again: drop it (and what input is pending)."""
        flush = getattr(bus, "flush", None)
        if callable(flush):
            with contextlib.suppress(can.CanError, OSError):
                flush()

    async def _connect(self) -> None:
        self._bus = await asyncio.to_thread(open_bus, self.address, self.slcan_settle_s)
        self._stop.clear()
        self._reader = threading.Thread(target=self._read_loop, name="dji-can-reader", daemon=True)
        self._reader.start()
        try:
            await self._first_angles()
        except BaseException:
            await self._shutdown_bus()
            raise

    def _lost(self, why: str) -> None:
        if self._closing or self._reconnect is not None:
            return
        if self._control is None:  # no control loop (info): nothing to resume
            self._emit("disconnected", f"DJI R SDK: link lost on {self.address} ({why})", fatal=True)
            return
        assert self._loop is not None
        self._reconnect = self._loop.create_task(self._reconnect_loop(why), name="dji-reconnect")

    async def _reconnect_loop(self, why: str) -> None:
        """The adapter went away: stop the loop (the gimbal's own timeout stops it), reopen, resume."""
        if self._control is not None:
            self._control.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._control
            self._control = None
        await self._shutdown_bus()
        self._emit("disconnected", f"DJI R SDK: link lost on {self.address} ({why}); reconnecting")
        await reconnect(self._connect, self.config, self.clock, self.address)  # close() cancels it
        self.core.reset()
        self._taken = False
        assert self._loop is not None
        self._control = self._loop.create_task(self._control_loop(), name="dji-control")
        self._reconnect = None
        self._emit("reconnected", f"DJI R SDK gimbal answering again on {self.address}")

    def _on_can(self, data: bytes) -> None:
        errors = self.parser.stats.errors
        for frame in self.parser.feed(data):
            try:
                self._on_frame(frame)
            except GimbalProtocolError as exc:
                self._events.emit_rate_limited("link_errors", f"gimbal sent a malformed reply: {exc}")
        if self.parser.stats.errors > errors:
            self._events.emit_rate_limited(
                "link_errors", f"DJI link errors: {self.parser.stats.errors} so far"
            )

    def _on_frame(self, frame: DjiFrame) -> None:
        if not frame.is_reply or frame.cmd_set != d.CMD_SET_GIMBAL or not frame.data:
            return
        if frame.data[0] != 0:
            self._events.emit_rate_limited(
                "board_error",
                f"DJI gimbal answered return code {frame.data[0]} to command 0x{frame.cmd_id:02X}",
            )
            return
        if frame.cmd_id != CmdId.ANGLES:
            return
        angles = d.parse_angles(frame.data)
        if angles.kind == AngleKind.ATTITUDE:
            self._attitude = angles
        elif angles.kind == AngleKind.JOINT:
            self._joint = angles
        if self._attitude is not None and self._joint is not None:
            self._answered.set()
            if angles.kind == AngleKind.ATTITUDE or self._latest is None:
                self._publish_angles(self._attitude, self._joint)

    def _publish_angles(self, attitude: d.Angles, joint: d.Angles) -> None:
        s = self.config.signs
        sample = Telemetry(
            t=self.clock.now(),
            imu_angles=(attitude.roll * s[0], attitude.pitch * s[1], attitude.yaw * s[2]),
            joint_angles=(joint.roll * s[0], joint.pitch * s[1], joint.yaw * s[2]),
        )
        self._publish(sample)

    async def _shutdown_bus(self) -> None:
        """Stop the reader and close the bus on the writer thread, after every frame queued before."""
        await self._writer.run(self._shutdown_bus_now)

    def _shutdown_bus_now(self) -> None:
        self._stop.set()
        if self._reader is not None:
            self._reader.join(timeout=1.0)
            self._reader = None
        if self._bus is not None:
            with contextlib.suppress(can.CanError, OSError):
                self._bus.shutdown()
            self._bus = None

    # ------------------------------------------------------------ events

    def __repr__(self) -> str:
        return f"DjiGimbal({self.address!r})"
