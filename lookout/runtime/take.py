"""The take folder: everything a running LookOut saw, decided and said, written as it happens.

    take.json        script, effective settings, controller config, versions, start (and end) time
    frames.jsonl     in order: runner inputs (start, command, hear), enrollments, and one line per tracked
                     frame (times, every actor's observation, the telemetry the controller used, runner
                     state, controller debug, the command and whether it was sent)
    telemetry.jsonl  every gimbal sample, with the speed last sent
    events.jsonl     every operator event
    guide.mjpeg      the tracked guide-camera frames (optional), so the take can be tracked again

Each JSONL line is flushed as it is written and take.json is replaced atomically, so a crash keeps
everything up to the last frame. `lookout replay` reads it back (lookout/runtime/replay.py).
"""

from __future__ import annotations

import logging
import platform
import sys
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from lookout import __version__
from lookout.camera.base import CameraFrame, GuideCamera
from lookout.control.config import ControllerConfig
from lookout.control.controller import ControlOutput
from lookout.errors import ConfigError
from lookout.gimbal.interface import Gimbal, SpeedCommand, Telemetry
from lookout.observations import Box, FrameObservation
from lookout.recording import JsonlWriter, MjpegWriter, jsonable, write_json_atomic
from lookout.runtime.events import OperatorEvent, Severity
from lookout.runtime.lookout_state import DaemonOptions
from lookout.script.model import ScriptFile
from lookout.script.runner import RunnerOutput
from lookout.settings import Settings

TAKE_VERSION = 1
TAKE_FILES = ("take.json", "frames.jsonl", "telemetry.jsonl", "events.jsonl")
GUIDE_VIDEO = "guide.mjpeg"

log = logging.getLogger(__name__)


def default_take_folder(root: Path, now: datetime | None = None) -> Path:
    """A new timestamped folder name under `root` (UTC, e.g. 2026-12-17T20-31-52Z)."""
    stamp = (now or datetime.now(UTC)).strftime("%Y-%m-%dT%H-%M-%SZ")
    folder, n = root / stamp, 1
    while folder.exists():
        n += 1
        folder = root / f"{stamp}-{n}"
    return folder


def versions() -> dict[str, str]:
    """The versions that decide how a take was computed."""
    import numpy

    found = {"lookout": __version__, "python": sys.version.split()[0], "numpy": numpy.__version__}
    found["platform"] = platform.platform()
    try:
        import cv2

        found["opencv"] = cv2.__version__
    except ImportError:  # pragma: no cover - opencv is a dependency
        pass
    return found


def take_info(
    script: ScriptFile,
    settings: Settings,
    controller: ControllerConfig,
    options: DaemonOptions,
    camera: GuideCamera,
    gimbal: Gimbal,
) -> dict[str, Any]:
    """What take.json says of the setup: the script as written, the effective settings, controller config
    and daemon options, the camera's name and the gimbal's type."""
    return {
        "script": script_record(script),
        "settings": settings.model_dump(mode="json"),
        "controller": controller.model_dump(mode="json"),
        "options": options.model_dump(mode="json"),
        "camera": getattr(camera, "name", type(camera).__name__),
        "gimbal": type(gimbal).__name__,
    }


def script_record(script: ScriptFile) -> dict[str, Any]:
    """A script file as JSON data: only the fields it set, by their names in the file."""
    return script.model_dump(mode="json", by_alias=True, exclude_unset=True)


def telemetry_record(sample: Telemetry | None) -> dict[str, Any] | None:
    """A telemetry sample as JSON data (every field, full precision)."""
    if sample is None:
        return None
    return {
        "t": sample.t,
        "imu_angles": sample.imu_angles,
        "joint_angles": sample.joint_angles,
        "gyro": sample.gyro,
        "acc": sample.acc,
    }


def observation_record(observation: FrameObservation) -> dict[str, Any]:
    """Every actor's observation as JSON data."""
    return {
        a: {"box": o.box, "state": o.state, "measured": o.measured} for a, o in observation.actors.items()
    }


def speed_list(speed: SpeedCommand) -> list[float]:
    """[yaw, pitch, roll] deg/s."""
    return [speed.yaw_dps, speed.pitch_dps, speed.roll_dps]


class TakeRecorder:
    """Writes one take into `folder` (created; refused when it already holds a take)."""

    def __init__(self, folder: Path, guide_video: bool = True, guide_quality: int = 85) -> None:
        if (folder / "take.json").exists():
            raise ConfigError(f"--take {folder}: already holds a take; give a new folder")
        folder.mkdir(parents=True, exist_ok=True)
        self.folder = folder
        self._info: dict[str, Any] = {}
        self._frames = JsonlWriter(folder / "frames.jsonl")
        self._telemetry = JsonlWriter(folder / "telemetry.jsonl")
        self._events = JsonlWriter(folder / "events.jsonl")
        self._video = MjpegWriter(folder / GUIDE_VIDEO, guide_quality) if guide_video else None
        # JPEG encoding (about 4 ms a 640x360 frame) runs off the event loop, one frame after another
        self._encoder = ThreadPoolExecutor(max_workers=1, thread_name_prefix="take-video")
        self._encoding: deque[Future[None]] = deque()
        self._video_error: BaseException | None = None
        self._sent = SpeedCommand()
        self._inputs = 0
        self._queued = 0
        self._closed = False

    @property
    def frames(self) -> int:
        """Frame lines written so far."""
        return self._frames.lines - self._inputs

    def begin(self, info: dict[str, Any]) -> None:
        """Write take.json: `info` (script, settings, controller, options...) plus versions and start time."""
        self._info = {
            "take_version": TAKE_VERSION,
            "started": datetime.now(UTC).isoformat(),
            "versions": versions(),
            "guide_video": GUIDE_VIDEO if self._video is not None else None,
            **info,
        }
        write_json_atomic(self.folder / "take.json", self._info)

    def input(self, kind: str, t: float, value: str | None = None) -> None:
        """A runner input other than an observation: start, command NAME, hear PHRASE."""
        self._inputs += 1
        self._frames.write({"type": "input", "kind": kind, "t": t, "value": value})

    def reload(self, t: float, script: ScriptFile) -> None:
        """Another script file runs from `t`: a fresh runner on `script`, started at `t`."""
        self._inputs += 1
        record = {"type": "input", "kind": "reload", "t": t, "value": None, "script": script_record(script)}
        self._frames.write(record)

    def enroll(self, actor: str, box: Box, frame_t: float | None) -> None:
        """An actor enrolled from `box` on the frame taken at `frame_t`."""
        self._inputs += 1
        self._frames.write({"type": "enroll", "actor": actor, "box": box, "frame_t": frame_t})

    def frame(
        self,
        frame: CameraFrame,
        observation: FrameObservation,
        telemetry: Telemetry | None,
        out: RunnerOutput,
        output: ControlOutput,
        *,
        clock_t: float,
        sent: bool,
        holds: tuple[str, ...],
    ) -> None:
        """One tracked frame: what the runner and the controller were given and what they decided."""
        video_index = None
        if self._video is not None:
            if (failed := self._video_failure()) is not None:
                raise failed  # a failed write stops the log here
            video_index = self._queued
            self._queued += 1
            self._encoding.append(self._encoder.submit(self._video.write, frame.image))
        self._frames.write(
            {
                "type": "frame",
                "t": observation.t,
                "clock": clock_t,
                "frame_size": observation.frame_size,
                "video_frame": video_index,
                "actors": observation_record(observation),
                "telemetry": telemetry_record(telemetry),
                "runner": {
                    "mode": out.mode,
                    "script": out.script_id,
                    "step": out.step_index,
                    "step_started_t": out.step_started_t,
                    "behavior": out.behavior.describe(),
                    "ended": out.ended,
                    "transitions": len(out.transitions),
                    "request": jsonable(out.request),
                    "feedback": [f.text for f in out.feedback],
                },
                "controller": jsonable(output.debug),
                "command": speed_list(output.speed),
                "release": output.release,
                "sent": sent,
                "holds": holds,
            }
        )

    def tick(self, t: float, telemetry: Telemetry | None) -> None:
        """The controller evaluated between frames at clock time `t` with this telemetry (for replay)."""
        self._inputs += 1  # not a frame
        self._frames.write({"type": "tick", "t": t, "telemetry": telemetry_record(telemetry)})

    def sent(self, speed: SpeedCommand) -> None:
        """The speed the control task last sent (stored with the following telemetry samples)."""
        self._sent = speed

    def telemetry(self, sample: Telemetry) -> None:
        """One gimbal sample."""
        record = telemetry_record(sample)
        assert record is not None
        record["sent"] = speed_list(self._sent)
        self._telemetry.write(record)

    def event(self, event: OperatorEvent) -> None:
        """One operator event."""
        if not self._closed:
            self._events.write(event.model_dump(mode="json"))

    def _video_failure(self) -> BaseException | None:
        """The first failed guide-video write among those finished so far (each is looked at once)."""
        while self._encoding and self._encoding[0].done():
            failed = self._encoding.popleft().exception()
            if failed is not None and self._video_error is None:
                self._video_error = failed
        return self._video_error

    def close(self, reason: str | None = None, **counts: int) -> None:
        """Finish every file and note the end (and `counts`, e.g. camera frames dropped) in take.json."""
        if self._closed:
            return
        self._closed = True
        self._encoder.shutdown(wait=True)
        for writer in (self._frames, self._telemetry, self._events, self._video):
            if writer is not None:
                writer.close()
        failed = self._video_failure()
        if self._info:
            self._info.update(
                ended=datetime.now(UTC).isoformat(),
                end_reason=reason,
                guide_video_error=None if failed is None else str(failed),
                frames=self.frames,
                telemetry_samples=self._telemetry.lines,
                events=self._events.lines,
                **counts,
            )
            write_json_atomic(self.folder / "take.json", self._info)


class TakeLog:
    """The daemon's take log: a failed write (disk full...) stops the log, never the daemon."""

    def __init__(self, recorder: TakeRecorder | None, say: Callable[[Severity, str, str], None]) -> None:
        self.recorder = recorder
        """The take being written; None when there is none, or once a write has failed."""
        self._say = say

    def write(self, entry: Callable[[TakeRecorder], None]) -> None:
        """Call `entry` with the recorder if there is one; a failure is logged and said, and stops the log."""
        if self.recorder is None:
            return
        try:
            entry(self.recorder)
        except Exception as exc:
            log.error("take log failed", exc_info=exc)
            self.recorder = None
            self._say("warning", f"take log stopped: {exc}", "take")
