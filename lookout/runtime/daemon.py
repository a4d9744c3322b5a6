"""The LookOut daemon and async embedding API: camera -> tracker -> script runner -> controller -> gimbal.

One event loop runs, under the Supervisor, the tasks for frame capture (latest-frame channel),
perception (the pipelined tracker in an executor), the 80 Hz gimbal control task, telemetry and gimbal
events, speech listening, speech feedback and a watchdog. Any hardware failure leaves the gimbal safe
(zero speed, control released) and is said to the operator.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import TracebackType

from lookout.audio.microphone import Microphone
from lookout.audio.recogniser import Heard, Recogniser
from lookout.audio.speaker import Speaker, announce
from lookout.camera.base import CameraFrame, GuideCamera
from lookout.camera.zoom import LoggingZoom, ZoomControl, ZoomFollower
from lookout.control.controller import Controller
from lookout.control.from_settings import controller_config
from lookout.control.zoom import star_frame
from lookout.errors import CameraError, ConfigError, LookOutError, ScriptError
from lookout.gimbal.interface import Gimbal
from lookout.observations import Box, FrameObservation
from lookout.runtime.actor_watch import ActorWatch
from lookout.runtime.clock import Clock, MonotonicClock
from lookout.runtime.events import OperatorEvent, Severity
from lookout.runtime.frame_hooks import FrameHook, FrameHooks
from lookout.runtime.gimbal_side import ZERO, GimbalSide
from lookout.runtime.lookout_state import DaemonOptions, LookOutState, script_phrases
from lookout.runtime.memory import limit_arenas, map_large_buffers
from lookout.runtime.perception import Perception, build_perception, check_enrollment
from lookout.runtime.queues import FifoChannel, LatestChannel
from lookout.runtime.speech_input import SpeechInput
from lookout.runtime.state import SharedState
from lookout.runtime.supervisor import RestartPolicy, Supervisor
from lookout.runtime.take import TakeLog, TakeRecorder, take_info
from lookout.script.loader import load_script
from lookout.script.model import CommandName, ScriptFile
from lookout.script.runner import RunnerOutput, ScriptRunner
from lookout.settings import Settings
from lookout.tracking.enrollment import Point
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Detector, Embedder

log = logging.getLogger(__name__)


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
        self.speaker = speaker
        self.clock: Clock = clock or MonotonicClock()
        self.options = options or DaemonOptions()
        self.controller = controller or Controller(controller_config(settings))
        self.zoom: ZoomControl = zoom or LoggingZoom()
        self._zoom = ZoomFollower(self.zoom)
        self._detector, self._embedder, self._tracker = detector, embedder, tracker
        self._watch = ActorWatch()
        self.shared = SharedState()
        self._take = TakeLog(take, self.say)
        self._on_frame = FrameHooks(on_frame, self.say)
        self._speech = SpeechInput(
            settings, microphone, recogniser, lambda: self.phrases, self.say, self.hear
        )
        self._gimbal = GimbalSide(
            gimbal,
            self.clock,
            self.controller,
            self.options,
            self.shared,
            self._take,
            self.say,
            go_manual=self._go_manual,
            emergency_stop=lambda reason: self.supervisor.emergency_stop(reason),
        )
        # Shutdown and restart deadlines are real-world safety limits: always on the real clock.
        self.supervisor = Supervisor(
            MonotonicClock(), safe_stop=self._gimbal.safe_stop, on_event=self.shared.emit
        )
        # Cues judge positions and sizes in the star camera's frame at the zoom in use (docs/scripts.md).
        self.runner = ScriptRunner(self.script, star_frame(self.controller))
        self._actors = {a.id: a for a in self.script.actors}
        self._frames: LatestChannel[CameraFrame] = LatestChannel(1)
        self._executor = ThreadPoolExecutor(max_workers=2, thread_name_prefix="lookout-perception")
        self._perception: Perception | None = None
        self._out: RunnerOutput | None = None
        self._started = False
        self._stopped = False
        self.calibration: dict[str, tuple[str, float]] = {}
        """Trigger check: per phrase, the text heard and its confidence."""
        self._spoken = self.shared.subscribe() if speaker is not None else None  # from the first message on
        self.frames_seen = 0
        self.results_seen = 0

    # ------------------------------------------------------------ public API

    async def start(self) -> None:
        """Open the gimbal (held still, released), load the models, start every task in manual mode."""
        if self._started:
            raise RuntimeError("LookOut already started")
        self._started = self._gimbal.started = True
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
            self.shared.add_listener(lambda event: self._take.write(lambda take: take.event(event)))
            setup = self.script, self.settings, self.controller.config, self.options, self.camera, self.gimbal
            self._take.write(lambda take: take.begin(take_info(*setup)))
        await self.gimbal.open()
        self._gimbal.send(ZERO, release=True)
        t = self.clock.now()
        self._take.write(lambda take: take.input("start", t, None))
        self._apply(self.runner.start(t))
        sup, opts = self.supervisor, self.options
        events, speaker = self._spoken, self.speaker
        if events is not None and speaker is not None:
            sup.start("speaker", lambda: announce(events, speaker), stop=events.close)
        sup.start("control", self._gimbal.control_loop, critical=True)
        sup.start("telemetry", self._gimbal.telemetry_loop)
        sup.start("gimbal-events", self._gimbal.gimbal_events)
        camera_restart = (
            RestartPolicy(opts.camera_restarts, opts.camera_backoff_s) if opts.camera_restarts else None
        )
        sup.start("capture", self._capture, critical=True, restart=camera_restart)
        sup.start("perception", self._perceive, critical=True, restart=RestartPolicy(2, 0.5))
        if self.microphone is not None:
            sup.start("speech", self._speech.listen, restart=RestartPolicy(2, 1.0))
        sup.start("watchdog", self._gimbal.watchdog, critical=True)
        sup.start("zoom", self._zoom.run, restart=RestartPolicy(2, 1.0))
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
        self._gimbal.safe = True
        if self._started:
            self._gimbal.send(ZERO, release=True)
        await self.supervisor.shutdown()
        await self._gimbal.close()
        if self._perception is not None:
            self._perception.fail_pending(LookOutError("LookOut stopped"))
        self._executor.shutdown(wait=False, cancel_futures=True)
        self.shared.close()
        reason, seen, dropped = self.supervisor.shutdown_reason, self.frames_seen, self._frames.dropped
        self._take.write(lambda take: take.close(reason, camera_frames=seen, dropped_frames=dropped))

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
        try:
            enrolled = await self._perception.enroll(actor, box, point, self._actors[actor].kind, timeout_s)
        except TimeoutError as exc:
            failed = self._camera_failure()
            if failed is not None:  # what went wrong first, then what it stopped
                raise CameraError(f"{failed}; so {actor} could not be enrolled") from exc
            raise CameraError(f"enroll {actor}: no camera frame within {timeout_s} s") from exc
        x, y, w, h = enrolled
        latest = self._perception.latest
        self._take.write(lambda take: take.enroll(actor, enrolled, latest.t if latest is not None else None))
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
        self._take.write(lambda take: take.input("command", t, name))
        out = self.runner.command(t, name)
        self._apply(out)
        return out

    def hear(self, phrase: str) -> RunnerOutput:
        """Feed a recognised phrase (a command, a call phrase or a speech cue)."""
        t = self.clock.now()
        self._take.write(lambda take: take.input("hear", t, phrase))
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
        self._take.write(lambda take: take.reload(t, script))
        self._apply(self.runner.start(t))
        self.say("info", f"script {script.name} loaded; manual mode", "script")

    def rehearse(self) -> FifoChannel[Heard]:
        """Until it is closed, every phrase heard, with its confidence and whatever its threshold, goes to
        this channel instead of acting (the trigger check)."""
        return self._speech.rehearse()

    @property
    def listening(self) -> bool:
        """True when a microphone feeds the recogniser."""
        return self.microphone is not None

    @property
    def microphone(self) -> Microphone | None:
        """The microphone; None when there is none, or once it has failed."""
        return self._speech.microphone

    @property
    def recogniser(self) -> Recogniser | None:
        """The speech recogniser; built when the speech task starts if none was given."""
        return self._speech.recogniser

    def events(self) -> AsyncIterator[OperatorEvent]:
        """Every OperatorEvent from now on; the iteration ends when LookOut stops. A slow reader loses the
        oldest unread events beyond a bound; a reader that stops (aclose, cancel, dropped) unsubscribes."""
        return self.shared.read_events()

    def say(self, severity: Severity, text: str, source: str) -> None:
        """Emit an operator event (spoken by the speaker task)."""
        level = {"info": logging.INFO, "warning": logging.WARNING, "error": logging.ERROR}[severity]
        log.log(level, "%s: %s", source, text)
        self.shared.emit(OperatorEvent(t=self.clock.now(), severity=severity, text=text, source=source))

    @property
    def state(self) -> LookOutState:
        """A snapshot of the daemon's state."""
        out = self._out
        command = self._gimbal.command
        cmd = command[1].speed if command is not None else ZERO
        return LookOutState(
            mode=self.shared.script.mode,
            script_id=out.script_id if out else None,
            step=out.step_index if out else 0,
            behavior=out.behavior.describe() if out else "",
            holds=tuple(sorted(self._gimbal.holds)),
            released=bool(self._gimbal.released),
            enrolled=tuple(sorted(self._perception.enrolled)) if self._perception else (),
            frames=self.frames_seen,
            results=self.results_seen,
            observation=self.shared.observation,
            telemetry=self.shared.telemetry,
            command=cmd,
        )

    @property
    def take(self) -> TakeRecorder | None:
        """The take being logged; None when there is none, or once a write to it failed."""
        return self._take.recorder

    @property
    def phrases(self) -> tuple[str, ...]:
        """Every phrase the script file listens for (commands, call phrases, speech cues)."""
        return script_phrases(self.script)

    # ------------------------------------------------------------ runner and gimbal

    def _apply(self, out: RunnerOutput) -> None:
        self._out = out
        self._gimbal.manual = out.mode == "manual"
        self._speech.follow_step(self.script, out)
        for fb in out.feedback:
            self.shared.emit(OperatorEvent(t=self.clock.now(), text=fb.text, source=f"script {fb.kind}"))
        if not self._gimbal.safe:
            self.shared.update_script(
                mode=out.mode, script_id=out.script_id, step=out.step_index, step_started_t=out.step_started_t
            )
        if out.mode == "manual":
            self._gimbal.command = None

    def _go_manual(self, why: str) -> None:
        if self._out is not None and self._out.mode == "automatic":
            log.info("manual mode: %s", why)
            self.command("manual")

    # ------------------------------------------------------------ tasks

    async def _capture(self) -> None:
        async for frame in self.camera.frames():
            self._gimbal.frame_came(self.clock.now())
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
            self._gimbal.result_came(self.clock.now())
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
            self._gimbal.command = (self.clock.now(), output)
            self._zoom.want(output.debug.zoom)
        holds = tuple(sorted(self._gimbal.holds))
        sent = out.mode == "automatic" and not holds and not self._gimbal.safe
        self._take.write(
            lambda take: take.frame(
                frame, observation, telemetry, out, output, clock_t=now, sent=sent, holds=holds
            )
        )
        self._on_frame(frame, observation, out, output)
