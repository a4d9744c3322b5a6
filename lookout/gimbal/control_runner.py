"""Where the 80 Hz control loop runs: its own process (default), a real-time thread, or an asyncio task."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable

from lookout.errors import GimbalError
from lookout.gimbal import commands as c
from lookout.gimbal.commands import Cmd, Vec3
from lookout.gimbal.control_process import ControlProcess
from lookout.gimbal.driver_config import DriverConfig, event_text
from lookout.gimbal.failsafe import CHECK_ALLOWANCE_PERIODS, AwakeSilence
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.safety import ControlStep
from lookout.gimbal.ticker import AsyncTicker, ThreadTicker, TickStats
from lookout.runtime.clock import Clock

log = logging.getLogger(__name__)

Write = Callable[[int, bytes], bool]
Emit = Callable[[str, str, bool], None]


class ControlRunner:
    """Runs ControlStep at `control_hz` and writes each CONTROL; requests and telemetry are posted to it."""

    def __init__(
        self,
        port: str,
        config: DriverConfig,
        clock: Clock,
        write: Write,
        emit: Emit,
        latest: Callable[[], Telemetry | None],
    ) -> None:
        self.port, self.config, self.clock = port, config, clock
        self._write, self._emit, self._latest = write, emit, latest
        self.step = ControlStep(
            config.limits, config.watchdog_s, config.telemetry_timeout_s, config.signs, config.high_res_speed
        )
        self.wire_stats = TickStats(1.0 / config.control_hz)  # when each CONTROL hit the wire
        self.ticker: ThreadTicker | AsyncTicker | None = None
        self.process: ControlProcess | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._homing: c.Control | None = None
        self._monitor_task: asyncio.Task[None] | None = None
        self._beat = time.monotonic()  # when the thread or task loop last ticked
        self.halted = False  # the loop failed or stalled: it writes nothing more
        self._halting = threading.Lock()  # a tick's check of `halted` and its write happen under it
        self.stopping = False

    @property
    def realtime(self) -> bool:
        """Whether the loop got real-time scheduling."""
        runner = self.process or self.ticker
        return bool(getattr(runner, "realtime", False))

    async def start(self, connected: bool) -> None:
        """Start the loop on the running event loop (and wait for a control process to be ready)."""
        self._loop = asyncio.get_running_loop()
        period = 1.0 / self.config.control_hz
        if self.config.loop == "process":
            await self._start_process(connected)
            return
        self._beat = time.monotonic()
        if self.config.loop == "thread":
            if self.config.switch_interval_s is not None:
                # How long a thread waits for the GIL another holds; process-wide, only ever lowered.
                sys.setswitchinterval(min(sys.getswitchinterval(), self.config.switch_interval_s))
            self.ticker = ThreadTicker(
                period, self._tick, self.config.spin_s, "gimbal-control", self.config.rt_priority
            )
        else:
            self.ticker = AsyncTicker(period, self._tick)
        self.ticker.start()
        if isinstance(self.ticker, ThreadTicker):
            self._monitor_task = self._loop.create_task(self._monitor(), name="gimbal-heartbeat")

    async def stop(self) -> None:
        """Stop the loop; after this returns no CONTROL is written by it any more."""
        self.stopping = True
        if self._monitor_task is not None:
            self._monitor_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._monitor_task
            self._monitor_task = None
        if self.process is not None:
            if self._loop is not None:
                with contextlib.suppress(ValueError, OSError):
                    self._loop.remove_reader(self.process.fileno)
            await asyncio.to_thread(self.process.stop)
            self.wire_stats.extend(self.process.stats.times)
            self.wire_stats.skipped += self.process.stats.skipped
        elif isinstance(self.ticker, ThreadTicker):
            await asyncio.to_thread(self.ticker.stop)
        elif isinstance(self.ticker, AsyncTicker):
            await self.ticker.stop_async()

    def request(self, command: SpeedCommand, t: float) -> None:
        """The newest speed request, made at clock time `t`."""
        if self.process is not None:
            self.process.shared.post_request(command, t)
        else:
            self.step.core.request(command, t)

    def telemetry(self, sample: Telemetry) -> None:
        """The newest telemetry sample (the thread and task loops read latest() themselves)."""
        if self.process is not None:
            self.process.shared.post_telemetry(sample.t, sample.joint_angles)

    def link(self, connected: bool) -> None:
        """The port was opened or lost."""
        self.step.core.reset()
        if self.process is not None:
            self.process.shared.set_link(connected)

    def set_homing(self, board_angles: Vec3 | None, speed_dps: float = 0.0) -> None:
        """Send an ANGLE-mode move to these board angles instead of speeds, or stop doing so."""
        self._homing = c.Control.angles(*board_angles, speed_dps) if board_angles is not None else None
        if self.process is not None:
            self.process.shared.set_homing(board_angles, speed_dps)
        if board_angles is None:
            self.step.core.reset()

    def set_released(self, released: bool) -> None:
        """Send NO_CONTROL every tick (control handed back to the board) instead of speeds, or stop."""
        self._homing = c.Control.release() if released else None
        if self.process is not None:
            self.process.shared.set_released(released)
        if not released:
            self.step.core.reset()

    def safe_stop(self) -> None:
        """Write zero speed, then NO_CONTROL."""
        self._write(Cmd.CONTROL, c.build_control(c.Control.speeds(0.0, 0.0, 0.0)))
        self._write(Cmd.CONTROL, c.build_control(c.Control.release()))

    async def _start_process(self, connected: bool) -> None:
        loop = self._loop
        assert loop is not None
        proc = ControlProcess(self.port, self.config)
        self.process = proc
        proc.shared.set_link(connected)
        ready = loop.create_future()

        def on_message() -> None:
            for kind, value in proc.receive():
                if kind == "ready" and not ready.done():
                    ready.set_result(value)
                elif kind == "event":
                    self._emit(value, event_text(value, self.config), False)
            if not proc.ended:
                return
            with contextlib.suppress(ValueError, OSError):
                loop.remove_reader(proc.fileno)
            if not self.stopping and not self.halted:
                self.halted = True
                self.safe_stop()
                self._emit("fatal", "gimbal control process died; gimbal stopped and released", True)

        loop.add_reader(proc.fileno, on_message)
        self._monitor_task = loop.create_task(self._monitor(), name="gimbal-heartbeat")
        try:
            await asyncio.wait_for(ready, 20.0)
        except TimeoutError as exc:
            await self.stop()
            raise GimbalError("gimbal control process did not start") from exc

    async def _monitor(self) -> None:
        """Beat for the control process; stop, release and report when the control loop's beat stops."""
        period, timeout = self.config.heartbeat_period_s, self.config.control_timeout_s
        last = time.monotonic()
        silence = AwakeSilence(last, CHECK_ALLOWANCE_PERIODS * period)  # our own pauses are not its silence
        while not self.stopping and not self.halted:
            await asyncio.sleep(period)
            now = time.monotonic()
            proc = self.process
            if proc is not None:
                proc.shared.beat_host(now)
            elif now - last > timeout:  # this process itself stalled: the control thread with it
                text = (
                    f"LookOut stalled for {round((now - last) * 1000)} ms, its control thread with it; the"
                    f" board's own {self.config.board_timeout_ms} ms timeout stops the gimbal in such a stall"
                )
                self._emit("host_stalled", text, False)
            last = now
            beat = proc.shared.control_beat() if proc is not None else self._beat
            silent = silence.check(now, beat)
            if beat > 0.0 and silent > timeout:  # 0: the control process has not ticked yet
                self._control_stalled(silent)
                return

    def _control_stalled(self, silent_s: float) -> None:
        # A tick stuck in its write must not block the stop; that tick stops the gimbal again once its
        # frame is out (see _tick), so nothing it wrote can outlast this stop.
        got = self._halting.acquire(timeout=0.05)
        self.halted = True
        if got:
            self._halting.release()
        what = "thread"
        if self.process is not None:
            what = "process"
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.process.pid, signal.SIGKILL)  # a hung process must never wake up and write
        self.safe_stop()
        self._emit(
            "fatal",
            f"gimbal control {what} stalled (no heartbeat for {round(silent_s * 1000)} ms);"
            " gimbal stopped and released",
            True,
        )

    def _tick(self) -> bool:
        self._beat = time.monotonic()
        try:
            payload, events = self.step.payload(self.clock.now(), self._latest(), self._homing)
            for kind in events:
                self._emit_threadsafe(kind, event_text(kind, self.config), False)
            with self._halting:  # a tick that hung and woke up after the stop must not write its speeds
                if self.halted:
                    return False
                self.wire_stats.record(time.perf_counter())
                self._write(Cmd.CONTROL, payload)
                if self._is_halted():  # halted during this write: the frame may have followed the stop
                    self.safe_stop()
                    return False
            return True
        except Exception as exc:  # a bug must not leave the gimbal turning
            log.exception("gimbal control loop failed")
            self.halted = True
            self.safe_stop()
            self._emit_threadsafe("fatal", f"gimbal control stopped after an internal error: {exc}", True)
            return False

    def _is_halted(self) -> bool:
        return self.halted  # read again: another thread may have set it since the last look

    def _emit_threadsafe(self, kind: str, message: str, fatal: bool) -> None:
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        with contextlib.suppress(RuntimeError):
            loop.call_soon_threadsafe(self._emit, kind, message, fatal)
