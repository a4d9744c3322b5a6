"""The real parts of a simulator run: tracking pipeline, script runner, controller and emulated gimbal."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from lookout.control.config import AxisLimits, CameraIntrinsics, ControllerConfig
from lookout.control.controller import Controller, ControllerDebug
from lookout.control.from_settings import framing_options
from lookout.control.request import ControlRequest
from lookout.control.zoom import star_view
from lookout.gimbal.interface import Telemetry
from lookout.observations import Box, FrameObservation
from lookout.runtime.lookout_state import script_phrases
from lookout.script.loader import load_script
from lookout.script.model import ScriptFile
from lookout.script.runner import Feedback, RunnerOutput, ScriptRunner
from lookout.settings import Settings
from lookout.sim.camera import VirtualCamera
from lookout.sim.gimbals import RealtimeGimbal, SteppedGimbal, emulator_config, motion_limits
from lookout.sim.render import ActorDebug
from lookout.sim.session import Ablation, Parts, SimOptions
from lookout.sim.speech import build_speech
from lookout.tracking.pipeline import TrackingPipeline
from lookout.vision.base import Frame

WORLD_EDGE_SOFT_ZONE_DEG = 2.0
"""The controller slows toward the world edge (the sim's joint limit) across this many degrees."""


class PipelineAdapter:
    """The tracking pipeline as the loop calls it: enroll from a box, then one observation per frame."""

    def __init__(self, pipeline: TrackingPipeline, kinds: Mapping[str, str] | None = None) -> None:
        self.pipeline = pipeline
        self.kinds = dict(kinds or {})

    def enroll(self, actor: str, frame: Frame, box: Box, t: float) -> None:
        """Enroll `actor` from the detection of its kind that best fits `box` (the box itself when none
        fits) in the frame of sim time `t`."""
        self.pipeline.enroll(frame, actor, box=box, t=t, kind=self.kinds.get(actor, "person"))

    def process(self, frame: Frame, t: float) -> FrameObservation:
        """Track the frame of sim time `t`."""
        actors = self.pipeline.step(frame, t)
        return FrameObservation(t, (frame.shape[1], frame.shape[0]), actors)


class RunnerAdapter:
    """The script runner in automatic mode from t = 0, fed each frame's observation."""

    def __init__(
        self,
        script: ScriptFile,
        frame_of_reference: Callable[[FrameObservation], FrameObservation] | None = None,
    ) -> None:
        self.script = script
        self.runner = ScriptRunner(script, frame_of_reference)
        self.feedback: list[Feedback] = []
        self._last = self._keep(self.runner.start(0.0))
        self._last = self._keep(self.runner.command(0.0, "automatic"))

    def request(self, t: float, observation: FrameObservation, telemetry: Telemetry) -> ControlRequest:
        """The active behavior's request after this frame's cues; hold when the runner gives none."""
        self._last = self._keep(self.runner.observe(observation))
        return self._last.request or ControlRequest("hold")

    def hear(self, t: float, phrase: str) -> None:
        """A phrase heard at `t`: a command, a call phrase or the current step's speech cue."""
        self._last = self._keep(self.runner.hear(t, phrase))

    def status(self) -> tuple[str, str]:
        """('main 1/3: frame walker', 'cue: 20 seconds')."""
        out = self._last
        steps = self.script.script(out.script_id).steps
        cue = steps[out.step_index].until
        behavior = f"{out.script_id} {out.step_index + 1}/{len(steps)}: {out.behavior.describe()}"
        if out.ended:
            return behavior, "script ended"
        return behavior, cue.describe() if cue is not None else "until a command"

    def _keep(self, out: RunnerOutput) -> RunnerOutput:
        self.feedback.extend(out.feedback)
        return out


FREE_YAW_DEG = 3600.0
"""Yaw joint range (+-) when the gimbal may turn past the world's edge: no limit a script can reach."""


def controller_config(ablate: Ablation, camera: VirtualCamera, free_yaw: bool = False) -> ControllerConfig:
    """The controller for this variant, with the guide camera's field of view and the world edge as joints
    (on yaw only without `free_yaw`)."""
    cw, ch = camera.crop_size
    f = camera.focal_px
    guide = CameraIntrinsics(
        hfov_deg=math.degrees(2 * math.atan(cw / 2 / f)), vfov_deg=math.degrees(2 * math.atan(ch / 2 / f))
    )
    base = ControllerConfig()
    (yaw_lo, yaw_hi), (pitch_lo, pitch_hi) = camera.angle_limits()
    return ControllerConfig(
        ablation="none" if ablate == "full" else ablate,
        guide=guide,
        yaw=AxisLimits(
            max_speed_dps=base.yaw.max_speed_dps,
            max_accel_dps2=base.yaw.max_accel_dps2,
            joint_range_deg=None if free_yaw else (yaw_lo, yaw_hi),
            soft_zone_deg=WORLD_EDGE_SOFT_ZONE_DEG,
        ),
        pitch=AxisLimits(
            max_speed_dps=base.pitch.max_speed_dps,
            max_accel_dps2=base.pitch.max_accel_dps2,
            joint_range_deg=(pitch_lo, pitch_hi),
            soft_zone_deg=WORLD_EDGE_SOFT_ZONE_DEG,
        ),
    )


def read_debug(debug: Any) -> dict[str, ActorDebug]:
    """Per-actor augmented point, weight and h from the controller's debug record."""
    if not isinstance(debug, ControllerDebug):
        return {}
    actors = set(debug.weights) | set(debug.augmented) | set(debug.h)
    return {
        a: ActorDebug(debug.augmented.get(a), debug.weights.get(a), debug.h.get(a)) for a in sorted(actors)
    }


def ensure_models(settings: Settings) -> None:
    """Build the model files that are missing or stale (idempotent)."""
    from lookout.vision.build import build_models

    build_models(settings)


class RealPartsFactory:
    """Builds the real parts for each run of one `lookout sim` session."""

    def __init__(self, settings: Settings, script_path: Path) -> None:
        self.settings = settings
        self.script = load_script(script_path)

    async def __call__(
        self,
        ablate: Ablation,
        start: tuple[float, float],
        camera: VirtualCamera,
        options: SimOptions,
        fps: float,
    ) -> Parts:
        """Fresh parts for one run, the gimbal starting at (yaw, pitch) degrees."""
        from lookout.vision.factory import load_detector, load_embedder
        from lookout.vision.roi import pass_budget

        detector = load_detector(self.settings)
        pipeline = TrackingPipeline(
            detector, load_embedder(self.settings), budget=pass_budget(self.settings.vision)
        )
        (yaw_lo, yaw_hi), (pitch_lo, pitch_hi) = camera.angle_limits()
        if options.free_yaw:
            yaw_lo, yaw_hi = -FREE_YAW_DEG, FREE_YAW_DEG
        emulated = emulator_config(start, (yaw_lo, yaw_hi), (pitch_lo, pitch_hi))
        limits = motion_limits((yaw_lo, yaw_hi), (pitch_lo, pitch_hi))
        gimbal: SteppedGimbal | RealtimeGimbal
        if options.realtime_pty or options.protocol is not None:
            gimbal = RealtimeGimbal(emulated, limits, options.protocol or "simplebgc")
            await gimbal.open()
        else:
            gimbal = SteppedGimbal(emulated, limits, watchdog_s=max(0.25, 2.5 / fps))
        config = controller_config(ablate, camera, options.free_yaw)
        controller = Controller(config.model_copy(update=framing_options(self.settings.control)))
        return Parts(
            pipeline=PipelineAdapter(pipeline, {a.id: a.kind for a in self.script.actors}),
            runner=RunnerAdapter(self.script, lambda obs: star_view(obs, controller.scale)),
            controller=controller,
            gimbal=gimbal,
            detector=detector,
            actors=tuple((a.id, a.kind) for a in self.script.actors),
            read_debug=read_debug,
            close=gimbal.close,
            speech=build_speech(
                script_phrases(self.script), options.say, options.wav, self.settings.audio.voice
            ),
        )
