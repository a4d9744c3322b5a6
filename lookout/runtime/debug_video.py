"""The live debug video: each tracked frame with the sim's overlays of the tracker and controller state."""

from __future__ import annotations

from pathlib import Path

from lookout.camera.base import CameraFrame
from lookout.control.controller import ControlOutput
from lookout.control.request import ControlRequest
from lookout.gimbal.interface import Telemetry
from lookout.observations import FrameObservation
from lookout.script.model import ScriptFile
from lookout.script.runner import RunnerOutput
from lookout.sim.camera import CropView
from lookout.sim.loop import FrameContext
from lookout.sim.parts import read_debug
from lookout.sim.render import VideoRenderer

_NO_TELEMETRY = Telemetry(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def cue_text(script: ScriptFile, out: RunnerOutput) -> str:
    """What the current step waits for: its cue, a command, or the end of the script."""
    cue = script.script(out.script_id).steps[out.step_index].until
    return "script ended" if out.ended else (cue.describe() if cue is not None else "until a command")


def overlay_context(
    script: ScriptFile,
    index: int,
    t: float,
    frame: CameraFrame,
    observation: FrameObservation,
    out: RunnerOutput,
    output: ControlOutput,
) -> FrameContext:
    """The sim renderer's view of one live frame; `t` is the take's clock (s since its first frame)."""
    steps = script.script(out.script_id).steps
    behavior = f"{out.mode} {out.script_id} {out.step_index + 1}/{len(steps)}: {out.behavior.describe()}"
    return FrameContext(
        index, t, frame.image, CropView(0, 0), _NO_TELEMETRY, observation,
        out.request or ControlRequest("hold"), output.speed, output.debug, behavior,
        cue_text(script, out), None, tuple(observation.actors),
    )  # fmt: skip


class DebugVideo:
    """A LookOut frame hook writing an annotated MJPEG stream (opened on the first frame)."""

    name = "debug video"

    def __init__(self, path: Path, script: ScriptFile, fps: float) -> None:
        self.path = path
        self.script = script
        self.fps = fps
        self.frames = 0
        self._renderer: VideoRenderer | None = None
        self._t0: float | None = None

    def __call__(
        self, frame: CameraFrame, observation: FrameObservation, out: RunnerOutput, output: ControlOutput
    ) -> None:
        """Draw and append one frame."""
        if self._renderer is None:
            self._renderer = VideoRenderer(self.path, observation.frame_size, self.fps)
        if self._t0 is None:
            self._t0 = frame.t
        t = frame.t - self._t0
        context = overlay_context(self.script, self.frames, t, frame, observation, out, output)
        self._renderer.write(context, read_debug(output.debug))
        self.frames += 1

    def close(self) -> None:
        """Finish the file."""
        if self._renderer is not None:
            self._renderer.close()
