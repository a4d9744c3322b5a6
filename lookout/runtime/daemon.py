"""The LookOut daemon and async embedding API: camera -> tracker -> script runner -> controller -> gimbal.

One event loop runs, under the Supervisor, the tasks for frame capture (latest-frame channel),
perception (the pipelined tracker in an executor), the 80 Hz gimbal control task, telemetry and gimbal
events, speech listening, speech feedback and a watchdog. Any hardware failure leaves the gimbal safe
(zero speed, control released) and is said to the operator.
"""

from __future__ import annotations

import asyncio
import functools
import logging
from collections.abc import AsyncIterator, Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import TracebackType

from lookout.audio.choose import active_phrases, build_recogniser
from lookout.audio.microphone import Microphone
from lookout.audio.recogniser import Heard, Recogniser, listen
from lookout.audio.speaker import Speaker, announce
from lookout.camera.base import CameraFrame, GuideCamera
from lookout.camera.zoom import LoggingZoom, ZoomControl
from lookout.control.controller import Controller, ControlOutput
from lookout.control.from_settings import controller_config
from lookout.control.zoom import star_frame
from lookout.errors import (
    AudioError,
    CameraError,
    ConfigError,
    InferenceStalledError,
    LookOutError,
    ScriptError,
)
from lookout.gimbal.interface import Gimbal, GimbalEvent, SpeedCommand
from lookout.observations import Box, FrameObservation
from lookout.runtime.actor_watch import ActorWatch
from lookout.runtime.clock import Clock, MonotonicClock
from lookout.runtime.events import OperatorEvent, Severity
from lookout.runtime.freshness import Cadence, perception_share, scaled
from lookout.runtime.lookout_state import DaemonOptions, LookOutState, script_phrases
from lookout.runtime.memory import limit_arenas, map_large_buffers
from lookout.runtime.perception import Perception, build_perception, check_enrollment
from lookout.runtime.queues import FifoChannel, LatestChannel
from lookout.runtime.state import SharedState
from lookout.runtime.supervisor import RestartPolicy, Supervisor
from lookout.runtime.take import TakeRecorder
from lookout.script.loader import load_script
from lookout.script.model import CommandName, ScriptFile
from lookout.script.runner import RunnerOutput, ScriptRunner
from lookout.settings import Settings
from lookout.tracking.tracker import Point, Tracker
from lookout.vision.base import Detector, Embedder

log = logging.getLogger(__name__)

ZERO = SpeedCommand()
FrameHook = Callable[[CameraFrame, FrameObservation, RunnerOutput, ControlOutput], None]
"""Called after each frame is tracked and controlled (the debug video)."""


async def _read_events(
    shared: SharedState, channel: LatestChannel[OperatorEvent]
) -> AsyncIterator[OperatorEvent]:
    try:
        async for event in channel:
            yield event
    finally:
        shared.unsubscribe(channel)


class LookOut:
    """A running LookOut: `await start()`, then enroll, command, hear, read `events()` and `state`."""

    def __init__(
        self,
        settings: Settings,
        script_file: Path | ScriptFile,
        camera: GuideCamera,
        gimbal: Gimbal,
        microphone: Microphone | None = None,
        speaker: Speaker | None = None,
        clock: Clock | None = None,
        detector: Detector | None = None,
        embedder: Embedder | None = None,
        *,
        recogniser: Recogniser | None = None,
        controller: Controller | None = None,
        tracker: Tracker | None = None,
        options: DaemonOptions | None = None,
        on_frame: FrameHook | Sequence[FrameHook] | None = None,
        take: TakeRecorder | None = None,
        zoom: ZoomControl | None = None,
    ) -> None:
        self.settings = settings
        self.script = script_file if isinstance(script_file, ScriptFile) else load_script(script_file)
        self.camera, self.gimbal = camera, gimbal
        self.microphone, self.speaker, self.recogniser = microphone, speaker, recogniser
        self.clock: Clock = clock or MonotonicClock()
        self.options = options or DaemonOptions()
        self.controller = controller or Controller(controller_config(settings))
        self.zoom: ZoomControl = zoom or LoggingZoom()
        self._zoom_wanted: asyncio.Queue[float] = asyncio.Queue()
        self._detector, self._embedder, self._tracker = detector, embedder, tracker
        self._on_frame = [] if on_frame is None else [on_frame] if callable(on_frame) else list(on_frame)
        self._watch = ActorWatch()
        self.take = take
        self.shared = SharedState()
        # Shutdown and restart deadlines are real-world safety limits: always on the real clock.
        self.supervisor = Supervisor(MonotonicClock(), safe_stop=self._safe_stop, on_event=self.shared.emit)
        # Cues judge positions and sizes in the star camera's frame at the zoom in use (docs/scripts.md).
        self.runner = ScriptRunner(self.script, star_frame(self.controller))
        self._actors = {a.id: a for a in self.script.actors}
        self._frames: LatestChannel[CameraFrame] = LatestChannel(1)
        self._executor = ThreadPoolExecutor(max_workers=2, thread_name_prefix="lookout-perception")
        self._perception: Perception | None = None
        self._out: RunnerOutput | None = None
        self._command: tuple[float, ControlOutput] | None = None
        self._holds: dict[str, bool] = {}  # reason -> also release control
        self._released: bool | None = None
        self._safe = False
        self._gimbal_closed = False
        self._started = False
        self._stopped = False
        self._rehearsal: FifoChannel[Heard] | None = None
        self.calibration: dict[str, tuple[str, float]] = {}
        """Trigger check: per phrase, the text heard and its confidence."""
        self._spoken = self.shared.subscribe() if speaker is not None else None  # from the first message on
        self._last_frame_t: float | None = None
        self._last_result_t: float | None = None
        self._frame_cadence, self._result_cadence = Cadence(), Cadence()
        self.frames_seen = 0
        self.results_seen = 0

    # ------------------------------------------------------------ public API

    async def start(self) -> None:
        """Open the gimbal (held still, released), load the models, start every task in manual mode."""
        if self._started:
            raise RuntimeError("LookOut already started")
        self._started = True
        map_large_buffers()  # before the models, their threads and the first frames are allocated
        limit_arenas()
        self._perception = await build_perception(
            self.settings,
            self._executor,
            self.options.embedder,
            self._detector,
            self._embedder,
            self._tracker,
        )
        if self.take is not None:
            take = self.take
            self.shared.add_listener(lambda event: self._log_take(lambda: take.event(event)))
            self._log_take(lambda: take.begin(self._take_info()))
        await self.gimbal.open()
        self._send(ZERO, release=True)
        t = self.clock.now()
        self._record_input("start", t)
        self._apply(self.runner.start(t))
        sup, opts = self.supervisor, self.options
        events, speaker = self._spoken, self.speaker
        if events is not None and speaker is not None:
            sup.start("speaker", lambda: announce(events, speaker), stop=events.close)
        sup.start("control", self._control_loop, critical=True)
        sup.start("telemetry", self._telemetry_loop)
        sup.start("gimbal-events", self._gimbal_events)
        camera_restart = (
            RestartPolicy(opts.camera_restarts, opts.camera_backoff_s) if opts.camera_restarts else None
        )
        sup.start("capture", self._capture, critical=True, restart=camera_restart)
        sup.start("perception", self._perceive, critical=True, restart=RestartPolicy(2, 0.5))
        if self.microphone is not None:
            sup.start("speech", self._listen, restart=RestartPolicy(2, 1.0))
        sup.start("watchdog", self._watchdog, critical=True)
        sup.start("zoom", self._zoom_loop, restart=RestartPolicy(2, 1.0))
        self.say(
            "info",
            f"LookOut ready: {self.script.name}, manual mode; say "
            f"{self.script.commands.phrase('automatic')!r} to go automatic",
            "daemon",
        )

    async def stop(self) -> None:
        """Zero speed, stop every task in order, release the gimbal and disconnect; idempotent."""
        if self._stopped:
            return
        self._stopped = True
        self._safe = True
        if self._started:
            self._send(ZERO, release=True)
        await self.supervisor.shutdown()
        await self._close_gimbal()
        if self._perception is not None:
            self._perception.fail_pending(LookOutError("LookOut stopped"))
        self._executor.shutdown(wait=False, cancel_futures=True)
        self.shared.close()
        if self.take is not None:
            take, reason = self.take, self.supervisor.shutdown_reason
            seen, dropped = self.frames_seen, self._frames.dropped
            self._log_take(lambda: take.close(reason, camera_frames=seen, dropped_frames=dropped))

    async def wait(self) -> str:
        """Wait until shutdown is requested (signal, footage end, critical failure); returns why."""
        return await self.supervisor.wait()

    async def __aenter__(self) -> LookOut:
        await self.start()
        return self

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.stop()

    async def enroll(
        self, actor: str, box: Box | None = None, point: Point | None = None, timeout_s: float = 5.0
    ) -> Box:
        """Enroll `actor` on the next frame from its box, the detection holding `point`, or (neither) the
        detection nearest the frame centre; returns the box used."""
        if actor not in self._actors:
            known = ", ".join(sorted(self._actors))
            raise ConfigError(f"enroll: no actor {actor!r} in {self.script.name} (actors: {known})")
        check_enrollment(actor, box, point)
        if self._perception is None:
            raise RuntimeError("LookOut.enroll before start()")
        done = self._perception.request_enroll(actor, box, point, self._actors[actor].kind)
        done.add_done_callback(lambda f: f.cancelled() or f.exception())  # no "never retrieved" if abandoned
        try:
            enrolled = await asyncio.wait_for(asyncio.shield(done), timeout_s)
        except TimeoutError as exc:
            done.cancel()
            failed = self._camera_failure()
            if failed is not None:  # what went wrong first, then what it stopped
                raise CameraError(f"{failed}; so {actor} could not be enrolled") from exc
            raise CameraError(f"enroll {actor}: no camera frame within {timeout_s} s") from exc
        x, y, w, h = enrolled
        if self.take is not None:
            take, latest = self.take, self._perception.latest
            self._log_take(lambda: take.enroll(actor, enrolled, latest.t if latest is not None else None))
        self.say("info", f"{actor} enrolled", "daemon")
        log.info("enrolled %s at (%.0f, %.0f, %.0f, %.0f)", actor, x, y, w, h)
        return enrolled

    def _camera_failure(self) -> str | None:
        """The capture task's last error when no frame has come, else None."""
        if self.frames_seen:
            return None
        try:
            error = self.supervisor.info("capture").error
        except KeyError:
            return None
        return None if error is None else str(error)

    def command(self, name: CommandName) -> RunnerOutput:
        """Carry out a command (automatic, manual, next, restart); ScriptError for an unknown one."""
        t = self.clock.now()
        self._record_input("command", t, name)
        out = self.runner.command(t, name)
        self._apply(out)
        return out

    def hear(self, phrase: str) -> RunnerOutput:
        """Feed a recognised phrase (a command, a call phrase or a speech cue)."""
        t = self.clock.now()
        self._record_input("hear", t, phrase)
        out = self.runner.hear(t, phrase)
        self._apply(out)
        return out

    def reload_script(self, source: Path | ScriptFile) -> None:
        """Run another script file from its start, in manual mode. A file that does not load is refused:
        ScriptError (said to the operator) and the current script runs on untouched."""
        try:
            script = source if isinstance(source, ScriptFile) else load_script(source)
        except ScriptError as exc:
            self.say("error", f"script not reloaded, {self.script.name} runs on: {exc}", "script")
            raise
        self._go_manual("script reloaded")
        self.script, self.runner = script, ScriptRunner(script, star_frame(self.controller))
        self._actors = {a.id: a for a in script.actors}
        t = self.clock.now()
        if self.take is not None:
            take = self.take
            self._log_take(
                lambda: take.reload(t, script.model_dump(mode="json", by_alias=True, exclude_unset=True))
            )
        self._apply(self.runner.start(t))
        self.say("info", f"script {script.name} loaded; manual mode", "script")

    def rehearse(self) -> FifoChannel[Heard]:
        """Until it is closed, every phrase heard, with its confidence and whatever its threshold, goes to
        this channel instead of acting (the trigger check)."""
        self._rehearsal = FifoChannel()
        return self._rehearsal

    @property
    def listening(self) -> bool:
        """True when a microphone feeds the recogniser."""
        return self.microphone is not None

    def events(self) -> AsyncIterator[OperatorEvent]:
        """Every OperatorEvent from now on; the iteration ends when LookOut stops. A slow reader loses the
        oldest unread events beyond a bound; a reader that stops (aclose, cancel, dropped) unsubscribes."""
        return _read_events(self.shared, self.shared.subscribe())

    def say(self, severity: Severity, text: str, source: str) -> None:
        """Emit an operator event (spoken by the speaker task)."""
        level = {"info": logging.INFO, "warning": logging.WARNING, "error": logging.ERROR}[severity]
        log.log(level, "%s: %s", source, text)
        self.shared.emit(OperatorEvent(t=self.clock.now(), severity=severity, text=text, source=source))

    @property
    def state(self) -> LookOutState:
        """A snapshot of the daemon's state."""
        out = self._out
        cmd = self._command[1].speed if self._command is not None else ZERO
        return LookOutState(
            mode=self.shared.script.mode,
            script_id=out.script_id if out else None,
            step=out.step_index if out else 0,
            behavior=out.behavior.describe() if out else "",
            holds=tuple(sorted(self._holds)),
            released=bool(self._released),
            enrolled=tuple(sorted(self._perception.enrolled)) if self._perception else (),
            frames=self.frames_seen,
            results=self.results_seen,
            observation=self.shared.observation,
            telemetry=self.shared.telemetry,
            command=cmd,
        )

    @property
    def phrases(self) -> tuple[str, ...]:
        """Every phrase the script file listens for (commands, call phrases, speech cues)."""
        return script_phrases(self.script)

    # ------------------------------------------------------------ take log

    def _take_info(self) -> dict[str, object]:
        return {
            "script": self.script.model_dump(mode="json", by_alias=True, exclude_unset=True),
            "settings": self.settings.model_dump(mode="json"),
            "controller": self.controller.config.model_dump(mode="json"),
            "options": self.options.model_dump(mode="json"),
            "camera": getattr(self.camera, "name", type(self.camera).__name__),
            "gimbal": type(self.gimbal).__name__,
        }

    def _record_input(self, kind: str, t: float, value: str | None = None) -> None:
        if self.take is not None:
            take = self.take
            self._log_take(lambda: take.input(kind, t, value))

    def _log_take(self, write: Callable[[], None]) -> None:
        """Write to the take log; a failure (disk full...) stops the log, never the daemon."""
        if self.take is None:
            return
        try:
            write()
        except Exception as exc:
            log.error("take log failed", exc_info=exc)
            self.take = None
            self.say("warning", f"take log stopped: {exc}", "take")

    # ------------------------------------------------------------ runner and gimbal

    def _apply(self, out: RunnerOutput) -> None:
        self._out = out
        self._follow_step(out)
        for fb in out.feedback:
            self.shared.emit(OperatorEvent(t=self.clock.now(), text=fb.text, source=f"script {fb.kind}"))
        if not self._safe:
            self.shared.update_script(
                mode=out.mode, script_id=out.script_id, step=out.step_index, step_started_t=out.step_started_t
            )
        if out.mode == "manual":
            self._command = None

    def _speed_now(self) -> tuple[SpeedCommand, bool]:
        """(speed, release) for this control tick."""
        manual = self._out is None or self._out.mode == "manual"
        release = self._safe or manual or any(self._holds.values())
        if self._safe or manual or self._holds or self._command is None:
            return ZERO, release
        made, output = self._command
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
            if self.take is not None:
                take = self.take
                self._log_take(lambda: take.tick(now, telemetry))
        return scaled(output.speed, share), release or output.release

    def _send(self, speed: SpeedCommand, release: bool) -> None:
        if self._gimbal_closed:
            return
        if release != self._released:
            self._released = release
            set_released = getattr(self.gimbal, "release", None)
            if set_released is not None:
                set_released(release)
        self.gimbal.set_speed(speed)
        if self.take is not None:
            self.take.sent(speed)  # only stores it

    def _hold(self, reason: str, text: str, severity: Severity, release: bool) -> None:
        if reason not in self._holds:
            self._holds[reason] = release
            self._send(ZERO, release or self._released is True)
            self.say(severity, text, reason)

    def _unhold(self, reason: str, text: str) -> None:
        if self._holds.pop(reason, None) is not None:
            self.say("info", text, reason)

    def _go_manual(self, why: str) -> None:
        if self._out is not None and self._out.mode == "automatic":
            log.info("manual mode: %s", why)
            self.command("manual")

    async def _safe_stop(self) -> None:
        """The supervisor's safe-stop path: zero speed, then NO_CONTROL, then disconnect."""
        self._safe = True
        self.shared.update_script(mode="safe_stop")
        self._send(ZERO, release=True)
        await self._close_gimbal()

    async def _close_gimbal(self) -> None:
        if self._gimbal_closed or not self._started:
            return
        self._gimbal_closed = True
        try:
            await self.gimbal.close()
        except Exception as exc:
            self.say("error", f"gimbal did not close cleanly: {exc}", "gimbal")

    # ------------------------------------------------------------ tasks

    async def _control_loop(self) -> None:
        period = 1.0 / self.options.control_hz
        while True:
            speed, release = self._speed_now()
            self._send(speed, release)
            await self.clock.sleep(period)

    async def _telemetry_loop(self) -> None:
        async for sample in self.gimbal.telemetry():
            self.shared.set_telemetry(sample)
            if self.take is not None:
                self._log_take(functools.partial(self.take.telemetry, sample))

    async def _gimbal_events(self) -> None:
        async for event in self.gimbal.events():
            self._on_gimbal_event(event)

    def _on_gimbal_event(self, event: GimbalEvent) -> None:
        if event.fatal:
            self.supervisor.emergency_stop(f"gimbal: {event.message}")
        elif event.kind == "disconnected":
            self._hold("gimbal", f"gimbal lost: {event.message}; gimbal stopped, manual mode", "error", True)
            self._go_manual("gimbal lost")
        elif event.kind == "reconnected":
            self._unhold("gimbal", f"{event.message}; manual mode until told to go")
        elif event.kind == "telemetry_lost":
            self._hold("telemetry", "gimbal telemetry lost; gimbal stopped", "error", False)
        elif event.kind == "telemetry_recovered":
            self._unhold("telemetry", "gimbal telemetry back")
        elif event.kind in ("board_error", "link_errors", "host_recovered", "link_write_failed"):
            self.say("warning", event.message, "gimbal")
        elif event.kind == "host_stalled":  # the fail-safe stopped (and released) the gimbal on its own
            self.say("error", event.message, "gimbal")
        else:  # connected, and the driver's own watchdog, which recovers by itself within a tick
            log.info("gimbal: %s", event.message)

    async def _capture(self) -> None:
        async for frame in self.camera.frames():
            self._last_frame_t = self.clock.now()
            self._frame_cadence.delivered(self._last_frame_t)
            if self._last_result_t is None:
                self._last_result_t = self._last_frame_t  # the first result is due from the first frame
            self.frames_seen += 1
            self._frames.put(frame)
        if self.options.end_of_footage == "stop":
            self.say("info", f"{self.camera.name} ended", "capture")
            self.supervisor.request_shutdown(f"{self.camera.name} ended")
            return
        raise CameraError(f"camera lost: {self.camera.name} stopped delivering frames")

    async def _perceive(self) -> None:
        assert self._perception is not None
        async for frame, observation in self._perception.track(aiter(self._frames)):
            self._last_result_t = self.clock.now()
            self._result_cadence.delivered(self._last_result_t)
            self.results_seen += 1
            self._on_observation(frame, observation)

    def _on_observation(self, frame: CameraFrame, observation: FrameObservation) -> None:
        self.shared.set_observation(observation)
        enrolled = self._perception.enrolled if self._perception is not None else {}
        for severity, text in self._watch.observe(observation, enrolled):
            self.say(severity, text, "tracker")
        out = self.runner.observe(observation)
        self._apply(out)
        telemetry = self.gimbal.latest()
        now = self.clock.now()
        output = self.controller.update(
            observation.t,
            out.request,
            observation,
            telemetry,
            behavior_changed=bool(out.transitions),
            now=now,
        )
        if out.mode == "automatic":
            self._command = (self.clock.now(), output)
            if output.debug.zoom != self.zoom.level:
                self._zoom_wanted.put_nowait(output.debug.zoom)
        if self.take is not None:
            take, clock_t, holds = self.take, now, tuple(sorted(self._holds))
            sent = out.mode == "automatic" and not self._holds and not self._safe
            self._log_take(
                lambda: take.frame(
                    frame, observation, telemetry, out, output, clock_t=clock_t, sent=sent, holds=holds
                )
            )
        for hook in tuple(self._on_frame):
            try:
                hook(frame, observation, out, output)
            except Exception as exc:  # a debug output must never stop the loop, nor the other outputs
                log.error("frame hook failed", exc_info=exc)
                self._on_frame.remove(hook)
                name = getattr(hook, "name", "debug output")
                self.say("warning", f"{name} stopped: {exc}", "debug")

    async def _zoom_loop(self) -> None:
        while True:
            level = await self._zoom_wanted.get()
            while not self._zoom_wanted.empty():  # only the newest level matters
                level = self._zoom_wanted.get_nowait()
            if level != self.zoom.level:
                await self.zoom.set_level(level)

    async def _listen(self) -> None:
        assert self.microphone is not None
        if self.recogniser is None:
            recogniser = await asyncio.to_thread(build_recogniser, self.settings, self.phrases)
            self.recogniser = recogniser.recogniser
            if recogniser.note:
                self.say("warning", recogniser.note, "speech")
        if self._out is not None:
            self._follow_step(self._out)
        try:
            async for heard in listen(self.microphone, self.recogniser, self._rehearsing):
                if self._rehearsing():
                    assert self._rehearsal is not None
                    self._rehearsal.put_nowait(heard)  # only checked, not acted on
                    continue
                self.say("info", f"heard {heard.phrase}", "speech")
                self.hear(heard.phrase)
        except AudioError as exc:  # no microphone: said once, and the take goes on without speech
            self.microphone = None
            self.say("warning", f"{exc}; speech commands are off (type them instead)", "speech")

    def _follow_step(self, out: RunnerOutput) -> None:
        """Listen for what can happen now; a reloaded script's new phrases are not in the recogniser."""
        recogniser = self.recogniser
        if recogniser is not None:
            active = active_phrases(self.script, out.script_id, out.step_index)
            recogniser.set_active([p for p in active if p in recogniser.phrases])

    def _rehearsing(self) -> bool:
        return self._rehearsal is not None and not self._rehearsal.closed

    async def _watchdog(self) -> None:
        opts = self.options
        while True:
            await self.clock.sleep(opts.watchdog_period_s)
            now = self.clock.now()
            if self._last_frame_t is None:
                continue
            frame_age = now - self._last_frame_t
            if frame_age > opts.camera_timeout_s:
                self._hold(
                    "camera",
                    f"camera lost: no frame for {frame_age:.1f} s; gimbal stopped and released",
                    "error",
                    True,
                )
                self._go_manual("camera lost")
                continue
            self._unhold("camera", "camera back; manual mode until told to go")
            result_age = now - (self._last_result_t or self._last_frame_t)
            if result_age > opts.inference_deadline_s:
                stall = InferenceStalledError(f"no tracking result for {result_age:.1f} s")
                self._hold("inference", f"inference stalled: {stall}; gimbal stopped", "error", False)
            else:
                self._unhold("inference", "tracking resumed")
