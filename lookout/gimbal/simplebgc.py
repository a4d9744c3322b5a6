"""The SimpleBGC driver: serial link, handshake, telemetry stream, 80 Hz control loop, reconnects."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import termios
import threading
import time

import serial
import serial_asyncio

from lookout.errors import GimbalConnectionError, GimbalError, GimbalProtocolError, GimbalTimeoutError
from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import MAX_PAYLOAD, Frame, FrameParser, encode_v2
from lookout.gimbal.commands import Cmd, Vec3
from lookout.gimbal.control_runner import ControlRunner
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.link import DriverStreams, reconnect
from lookout.gimbal.ticker import TickStats
from lookout.gimbal.wire import write_all
from lookout.runtime.clock import Clock, MonotonicClock

log = logging.getLogger(__name__)


class _Link(asyncio.Protocol):
    def __init__(self, owner: SimpleBGCGimbal) -> None:
        self.owner = owner
        self.lost = asyncio.Event()

    def data_received(self, data: bytes) -> None:
        self.owner._on_bytes(data)

    def connection_lost(self, exc: Exception | None) -> None:
        self.lost.set()


class SimpleBGCGimbal(DriverStreams):
    """A BaseCam SimpleBGC board on a serial port, behind the Gimbal interface."""

    def __init__(self, port: str, config: DriverConfig | None = None, clock: Clock | None = None) -> None:
        self.port = port
        self.config = config or DriverConfig()
        self.clock: Clock = clock or MonotonicClock()
        super().__init__(self.clock)
        self.board: c.BoardInfo | None = None
        # Long enough for the longest frame at this baud rate, twice over, plus scheduling slack.
        stall_s = 0.02 + 2.0 * (MAX_PAYLOAD + 6) * 10.0 / self.config.baud
        self.parser = FrameParser(accept_v1=self.config.accept_v1, stall_s=stall_s)
        self.control = ControlRunner(
            port, self.config, self.clock, self._write, self._events.emit, self.latest
        )
        self._control_started = False
        self._poller: asyncio.Task[None] | None = None
        self._waiters: dict[tuple[int, int], asyncio.Future[Frame]] = {}
        self._write_lock = threading.Lock()
        self._fd: int | None = None
        self._transport: asyncio.BaseTransport | None = None
        self._link: _Link | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._supervisor: asyncio.Task[None] | None = None
        self._poll = False
        self._closing = False
        self.write_drops = 0

    # ------------------------------------------------------------ Gimbal interface

    async def open(self, start_control: bool = True) -> None:
        """Connect, handshake, configure, start the telemetry stream, the control loop and reconnects.

        With start_control=False only the handshake runs: the board is left as it is (for `info`).
        """
        self._loop = asyncio.get_running_loop()
        self._closing = False
        await self._connect(configure=start_control)
        self._emit("connected", f"gimbal connected: board {self._board_str()}")
        if not start_control:
            return
        await self._first_telemetry(2.0 * self.config.telemetry_timeout_s)
        self._control_started = True
        await self.control.start(self._fd is not None)
        if self._poll:
            self._poller = self._loop.create_task(self._poll_telemetry(), name="gimbal-poll")
        self._supervisor = self._loop.create_task(self._supervise(), name="gimbal-supervisor")

    def set_speed(self, command: SpeedCommand) -> None:
        """Request camera speeds; the control loop sends them (clamped) until they go stale."""
        self.control.request(command, self.clock.now())

    def release(self, released: bool = True) -> None:
        """Hand control back to the board (NO_CONTROL each tick, e.g. manual mode) or take it again."""
        self.control.set_released(released)

    async def close(self) -> None:
        """Stop the control loop, send zero speed, then NO_CONTROL, stop the stream and disconnect."""
        self._closing = True
        started = self._control_started
        await self.control.stop()
        for task in (self._supervisor, self._poller):
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        self._supervisor = self._poller = None
        if self._fd is not None and started:
            self.control.safe_stop()
            self._write(
                Cmd.DATA_STREAM_INTERVAL,
                rt.build_stream_interval(rt.StreamInterval(Cmd.REALTIME_DATA_CUSTOM, 0)),
            )
            with contextlib.suppress(OSError):
                await asyncio.to_thread(termios.tcdrain, self._fd)
        self._disconnect()
        self._close_streams()

    # ------------------------------------------------------------ extras

    async def home(
        self, angles: Vec3 = (0.0, 0.0, 0.0), speed_dps: float = 30.0, timeout_s: float = 10.0
    ) -> bool:
        """Move to joint `angles` (roll, pitch, yaw) in ANGLE mode; True once within 1 deg of them."""
        s = self.config.signs
        self.control.set_homing((angles[0] * s[0], angles[1] * s[1], angles[2] * s[2]), speed_dps)
        try:
            end = self.clock.now() + timeout_s
            while self.clock.now() < end:
                tel = self._latest
                if tel is not None and all(
                    abs(j - a) < 1.0 for j, a in zip(tel.joint_angles, angles, strict=True)
                ):
                    return True
                await self.clock.sleep(0.02)
            return False
        finally:
            self.control.set_homing(None)

    async def board_info(self) -> c.BoardInfo:
        """Ask the board for BOARD_INFO again."""
        reply = await self._ask(Cmd.BOARD_INFO, c.build_board_info_request(), (Cmd.BOARD_INFO, -1))
        return c.parse_board_info(reply.payload)

    async def _first_telemetry(self, timeout_s: float) -> None:
        samples = self._telemetry.subscribe()
        with contextlib.suppress(TimeoutError, StopAsyncIteration):
            await asyncio.wait_for(anext(samples), timeout_s)
        await samples.aclose()  # type: ignore[attr-defined]

    async def realtime_data(self) -> rt.RealtimeData:
        """Ask the board for one REALTIME_DATA_4 sample."""
        reply = await self._ask(Cmd.REALTIME_DATA_4, b"", (Cmd.REALTIME_DATA_4, -1))
        return rt.parse_realtime_data_4(reply.payload)

    async def angles(self) -> rt.Angles:
        """Ask the board for GET_ANGLES (board signs): IMU and target angles, target speeds."""
        reply = await self._ask(Cmd.GET_ANGLES, b"", (Cmd.GET_ANGLES, -1))
        return rt.parse_angles(reply.payload)

    async def motors(self, on: bool) -> None:
        """Switch the motors on or off (normal mode); waits for CONFIRM."""
        cmd = Cmd.MOTORS_ON if on else Cmd.MOTORS_OFF
        await self._ask(cmd, b"" if on else c.build_motors_off(), (Cmd.CONFIRM, cmd))

    @property
    def wire_stats(self) -> TickStats:
        """When each CONTROL was written (for the benchmark)."""
        return self.control.wire_stats

    @property
    def connected(self) -> bool:
        """True while the serial link is up."""
        return self._fd is not None

    # ------------------------------------------------------------ connection

    async def _connect(self, configure: bool = True) -> None:
        loop = asyncio.get_running_loop()
        try:
            transport, link = await serial_asyncio.create_serial_connection(
                loop, lambda: _Link(self), self.port, baudrate=self.config.baud
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise GimbalConnectionError(f"{self.port}: cannot open: {exc}") from exc
        self._transport, self._link = transport, link
        with self._write_lock:
            self._fd = transport.serial.fd
        self._resync()  # whatever the line held before we asked for anything is not an answer
        self.control.link(True)
        try:
            self.board = await self.board_info()
            if configure:
                await self._configure()
        except BaseException:
            self._disconnect()
            raise

    async def _configure(self) -> None:
        lim = self.config.limits
        accel = min(65535, round(lim.max_accel_dps2))
        config = c.ControlConfig(
            timeout_ms=self.config.board_timeout_ms, acc_limit_dps2=(accel, accel, accel), no_confirm=True
        )
        await self._ask(Cmd.CONTROL_CONFIG, c.build_control_config(config), (Cmd.CONFIRM, Cmd.CONTROL_CONFIG))
        interval = max(1, round(1000.0 / self.config.telemetry_hz))
        stream = rt.StreamInterval(Cmd.REALTIME_DATA_CUSTOM, interval, rt.STREAM_FLAGS)
        try:
            await self._ask(
                Cmd.DATA_STREAM_INTERVAL,
                rt.build_stream_interval(stream),
                (Cmd.CONFIRM, Cmd.DATA_STREAM_INTERVAL),
            )
            self._poll = False
        except GimbalError as exc:  # older firmware: ask for each sample from the control loop
            log.warning("%s: no telemetry stream (%s); polling instead", self.port, exc)
            self._poll = True

    def _disconnect(self) -> None:
        with self._write_lock:
            self._fd = None
        self.control.link(False)
        if self._transport is not None:
            self._transport.close()
            self._transport = None
        for fut in self._waiters.values():
            if not fut.done():
                fut.set_exception(GimbalConnectionError(f"{self.port}: link lost"))
        self._waiters.clear()

    async def _supervise(self) -> None:
        while not self._is_closing():
            assert self._link is not None
            await self._link.lost.wait()
            if self._is_closing():
                return
            self._disconnect()
            self._emit("disconnected", f"gimbal link lost on {self.port}; reconnecting")
            if await reconnect(self._connect, self.config, self.clock, self.port, self._is_closing):
                self._emit("reconnected", f"gimbal reconnected: board {self._board_str()}")

    def _is_closing(self) -> bool:
        return self._closing

    async def _poll_telemetry(self) -> None:
        request = rt.build_realtime_custom_request(rt.STREAM_FLAGS)
        while True:
            await asyncio.sleep(1.0 / self.config.telemetry_hz)
            self._write(Cmd.REALTIME_DATA_CUSTOM, request)

    # ------------------------------------------------------------ wire

    def _resync(self) -> None:
        """Drop what the line and the parser hold (unread input, a pending partial frame) before asking."""
        with self._write_lock:
            if self._fd is not None:
                with contextlib.suppress(OSError):
                    termios.tcflush(self._fd, termios.TCIFLUSH)
        before = self.parser.stats.errors
        self._handle(self.parser.flush(), before)

    def _write(self, cmd: int, payload: bytes) -> bool:
        data = encode_v2(cmd, payload)
        with self._write_lock:
            if self._fd is None:
                return False
            try:
                written = write_all(self._fd, data)
            except OSError:
                return False  # the reader side reports the lost link
        if written < len(data):
            self.write_drops += 1  # the next tick resends; a frame cut short is said as well
            if written > 0:
                text = f"gimbal link: {Cmd(cmd).name} cut short at {written} of {len(data)} bytes"
                if self._loop is not None and not self._loop.is_closed():
                    self._loop.call_soon_threadsafe(self._events.emit_rate_limited, "link_write_failed", text)
            return False
        return True

    async def _ask(self, cmd: int, payload: bytes, key: tuple[int, int]) -> Frame:
        loop = asyncio.get_running_loop()
        for _ in range(self.config.retries):
            fut: asyncio.Future[Frame] = loop.create_future()
            self._waiters[key] = fut
            if not self._write(cmd, payload):
                raise GimbalConnectionError(f"{self.port}: cannot write {Cmd(cmd).name}")
            try:
                return await asyncio.wait_for(fut, self.config.reply_timeout_s)
            except TimeoutError:
                self._resync()
                continue
            finally:
                if self._waiters.get(key) is fut:
                    del self._waiters[key]
        raise GimbalTimeoutError(
            f"{self.port}: no reply to {Cmd(cmd).name} after {self.config.retries} tries"
        )

    def _resolve(self, key: tuple[int, int], frame: Frame | None, error: Exception | None = None) -> bool:
        fut = self._waiters.get(key)
        if fut is None or fut.done():
            return False
        if error is not None:
            fut.set_exception(error)
        else:
            fut.set_result(frame)  # type: ignore[arg-type]
        return True

    def _on_bytes(self, data: bytes) -> None:
        before = self.parser.stats.errors
        self._handle(self.parser.feed(data, time.monotonic()), before)

    def _handle(self, frames: list[Frame], errors_before: int) -> None:
        for frame in frames:
            try:
                self._on_frame(frame)
            except GimbalProtocolError as exc:
                log.debug("bad frame from %s: %s", self.port, exc)
                self._events.emit_rate_limited("link_errors", f"gimbal sent a malformed reply: {exc}")
        if self.parser.stats.errors > errors_before:
            self._events.emit_rate_limited(
                "link_errors", f"gimbal link errors: {self.parser.stats.errors} so far"
            )

    def _on_frame(self, frame: Frame) -> None:
        if frame.cmd == Cmd.REALTIME_DATA_CUSTOM:
            self._publish_realtime(rt.parse_realtime_custom(frame.payload, rt.STREAM_FLAGS))
        elif frame.cmd == Cmd.REALTIME_DATA_4:
            self._publish_realtime(rt.parse_realtime_data_4(frame.payload))
            self._resolve((frame.cmd, -1), frame)
        elif frame.cmd == Cmd.CONFIRM:
            confirm = c.parse_confirm(frame.payload)
            self._resolve((Cmd.CONFIRM, confirm.cmd), frame)
        elif frame.cmd == Cmd.ERROR:
            err = c.parse_error(frame.payload)
            failed = err.cmd if err.cmd is not None else err.data[0]
            exc = GimbalProtocolError(f"board answered ERROR {err.code} to command {failed}")
            keys = ((int(Cmd.CONFIRM), failed), (failed, -1))
            if not any([self._resolve(key, None, exc) for key in keys]):
                self._emit("board_error", f"gimbal board reported error {err.code} for command {failed}")
        else:
            self._resolve((frame.cmd, -1), frame)

    def _publish_realtime(self, data: rt.RealtimeData) -> None:
        sample = rt.to_telemetry(data, self.clock.now(), self.config.signs)
        self.control.telemetry(sample)
        self._publish(sample)

    # ------------------------------------------------------------ events

    def _board_str(self) -> str:
        b = self.board
        return f"{b.board_str} firmware {b.firmware_str}" if b else "unknown"

    def __repr__(self) -> str:
        return f"SimpleBGCGimbal({self.port!r})"
