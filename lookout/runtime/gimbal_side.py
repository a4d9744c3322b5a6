"""The daemon's gimbal side: what the gimbal is sent on each control tick, and what holds it still.

The 80 Hz control task sends the newest controller output while perception keeps delivering
(lookout/runtime/freshness.py), else zero speed: in manual mode, under a hold, after the safe stop.
Holds come from the watchdog (camera lost, inference stalled) and the gimbal's events (link or
telemetry lost). The safe stop sends zero speed, then NO_CONTROL, then disconnects.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable

from lookout.control.controller import Controller, ControlOutput
from lookout.errors import InferenceStalledError
from lookout.gimbal.interface import Gimbal, GimbalEvent, SpeedCommand
from lookout.runtime.clock import Clock
from lookout.runtime.events import Severity
from lookout.runtime.freshness import Cadence, perception_share, scaled
from lookout.runtime.lookout_state import DaemonOptions
from lookout.runtime.state import SharedState
from lookout.runtime.take import TakeLog, TakeRecorder

log = logging.getLogger(__name__)

ZERO = SpeedCommand()


class GimbalSide:
    """One LookOut's control, telemetry, gimbal-event and watchdog tasks, its holds and its safe stop."""

    def __init__(
        self,
        gimbal: Gimbal,
        clock: Clock,
        controller: Controller,
        options: DaemonOptions,
        shared: SharedState,
        take: TakeLog,
        say: Callable[[Severity, str, str], None],
        go_manual: Callable[[str], None],
        emergency_stop: Callable[[str], None],
    ) -> None:
        self.gimbal, self.clock, self.controller, self.options = gimbal, clock, controller, options
        self._shared, self._take, self._say = shared, take, say
        self._go_manual, self._emergency_stop = go_manual, emergency_stop
        self.manual = True
        """The runner is in manual mode (or has not started): zero speed, control released."""
        self.command: tuple[float, ControlOutput] | None = None
        """(clock time, output): the controller's newest output in automatic mode."""
        self.holds: dict[str, bool] = {}  # reason -> also release control
        self.released: bool | None = None
        """The release last sent (None before the first send)."""
        self.safe = False
        """Stopping or safe-stopped: zero speed and released from now on."""
        self.started = False
        """Set when LookOut starts: from then on stopping closes the gimbal."""
        self.closed = False
        self._last_frame_t: float | None = None
        self._last_result_t: float | None = None
        self._frame_cadence, self._result_cadence = Cadence(), Cadence()

    def frame_came(self, t: float) -> None:
        """A camera frame came at clock time `t`."""
        self._last_frame_t = t
        self._frame_cadence.delivered(t)
        if self._last_result_t is None:
            self._last_result_t = t  # the first result is due from the first frame

    def result_came(self, t: float) -> None:
        """A tracking result came at clock time `t`."""
        self._last_result_t = t
        self._result_cadence.delivered(t)

    def speed_now(self) -> tuple[SpeedCommand, bool]:
        """(speed, release) for this control tick."""
        release = self.safe or self.manual or any(self.holds.values())
        if self.safe or self.manual or self.holds or self.command is None:
            return ZERO, release
        made, output = self.command
        now = self.clock.now()
        share = perception_share(
            now, made, self._result_cadence, self._frame_cadence, self.options.command_ttl_s
        )
        if share <= 0.0:
            return ZERO, release
        # The control law runs on every tick between frames, turning with the gimbal's measured rotation.
        telemetry = self.gimbal.latest()
        ticked = self.controller.tick(now, telemetry)
        if ticked is not None:
            output = ticked
            self._take.write(lambda take: take.tick(now, telemetry))
        return scaled(output.speed, share), release or output.release

    def send(self, speed: SpeedCommand, release: bool) -> None:
        """Send `speed`, switching control to released or held first if that changed; nothing once closed."""
        if self.closed:
            return
        if release != self.released:
            self.released = release
            set_released = getattr(self.gimbal, "release", None)
            if set_released is not None:
                set_released(release)
        self.gimbal.set_speed(speed)
        if self._take.recorder is not None:
            self._take.recorder.sent(speed)  # only stores it

    def hold(self, reason: str, text: str, severity: Severity, release: bool) -> None:
        """Hold the gimbal still (and released if `release`) for `reason`, saying `text` once."""
        if reason not in self.holds:
            self.holds[reason] = release
            self.send(ZERO, release or self.released is True)
            self._say(severity, text, reason)

    def unhold(self, reason: str, text: str) -> None:
        """End the hold for `reason`, saying `text`, if there was one."""
        if self.holds.pop(reason, None) is not None:
            self._say("info", text, reason)

    async def safe_stop(self) -> None:
        """The supervisor's safe-stop path: zero speed, then NO_CONTROL, then disconnect."""
        self.safe = True
        self._shared.update_script(mode="safe_stop")
        self.send(ZERO, release=True)
        await self.close()

    async def close(self) -> None:
        """Disconnect the gimbal once, if LookOut started; a failure to close is said."""
        if self.closed or not self.started:
            return
        self.closed = True
        try:
            await self.gimbal.close()
        except Exception as exc:
            self._say("error", f"gimbal did not close cleanly: {exc}", "gimbal")

    # ------------------------------------------------------------ tasks

    async def control_loop(self) -> None:
        """Send the speed for each tick at `control_hz`."""
        period = 1.0 / self.options.control_hz
        while True:
            speed, release = self.speed_now()
            self.send(speed, release)
            await self.clock.sleep(period)

    async def telemetry_loop(self) -> None:
        """Share and log every telemetry sample."""
        async for sample in self.gimbal.telemetry():
            self._shared.set_telemetry(sample)
            self._take.write(functools.partial(TakeRecorder.telemetry, sample=sample))

    async def gimbal_events(self) -> None:
        """Act on every gimbal event."""
        async for event in self.gimbal.events():
            self.on_gimbal_event(event)

    def on_gimbal_event(self, event: GimbalEvent) -> None:
        """Safe-stop on a fatal event, hold while the link or the telemetry is lost, say the rest."""
        if event.fatal:
            self._emergency_stop(f"gimbal: {event.message}")
        elif event.kind == "disconnected":
            self.hold("gimbal", f"gimbal lost: {event.message}; gimbal stopped, manual mode", "error", True)
            self._go_manual("gimbal lost")
        elif event.kind == "reconnected":
            self.unhold("gimbal", f"{event.message}; manual mode until told to go")
        elif event.kind == "telemetry_lost":
            self.hold("telemetry", "gimbal telemetry lost; gimbal stopped", "error", False)
        elif event.kind == "telemetry_recovered":
            self.unhold("telemetry", "gimbal telemetry back")
        elif event.kind in ("board_error", "link_errors", "host_recovered", "link_write_failed"):
            self._say("warning", event.message, "gimbal")
        elif event.kind == "host_stalled":  # the fail-safe stopped (and released) the gimbal on its own
            self._say("error", event.message, "gimbal")
        else:  # connected, and the driver's own watchdog, which recovers by itself within a tick
            log.info("gimbal: %s", event.message)

    async def watchdog(self) -> None:
        """Hold while no camera frame (also manual mode) or no tracking result comes in time."""
        opts = self.options
        while True:
            await self.clock.sleep(opts.watchdog_period_s)
            now = self.clock.now()
            if self._last_frame_t is None:
                continue
            frame_age = now - self._last_frame_t
            if frame_age > opts.camera_timeout_s:
                self.hold(
                    "camera",
                    f"camera lost: no frame for {frame_age:.1f} s; gimbal stopped and released",
                    "error",
                    True,
                )
                self._go_manual("camera lost")
                continue
            self.unhold("camera", "camera back; manual mode until told to go")
            result_age = now - (self._last_result_t or self._last_frame_t)
            if result_age > opts.inference_deadline_s:
                stall = InferenceStalledError(f"no tracking result for {result_age:.1f} s")
                self.hold("inference", f"inference stalled: {stall}; gimbal stopped", "error", False)
            else:
                self.unhold("inference", "tracking resumed")
