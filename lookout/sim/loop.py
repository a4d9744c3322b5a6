"""The closed loop over footage: crop -> tracker -> script runner -> controller -> gimbal -> crop."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from lookout.audio.recogniser import Heard
from lookout.control.request import ControlRequest, FramingTarget
from lookout.control.zoom import scale_point, scale_radii
from lookout.errors import DataError
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.observations import Box, FrameObservation
from lookout.sim.camera import CropView, VirtualCamera
from lookout.sim.footage import WorldFrame
from lookout.sim.metrics import FrameRecord
from lookout.vision.base import Frame

log = logging.getLogger(__name__)


class FramePipeline(Protocol):
    """Detector, embedder and tracker run synchronously on one guide-camera frame."""

    def enroll(self, actor: str, frame: Frame, box: Box, t: float) -> None:
        """Enroll `actor` from its box in `frame` (crop pixels) taken at time `t`."""
        ...

    def process(self, frame: Frame, t: float) -> FrameObservation:
        """Track every enrolled actor in `frame` taken at time `t`."""
        ...


class RequestSource(Protocol):
    """The script runner as the loop sees it: what the controller should do now."""

    def request(self, t: float, observation: FrameObservation, telemetry: Telemetry) -> ControlRequest:
        """The control request for time `t`, after evaluating cues on this observation."""
        ...

    def status(self) -> tuple[str, str]:
        """A short description of the current behavior and the cue it waits on."""
        ...

    def hear(self, t: float, phrase: str) -> None:
        """A phrase the recogniser heard at time `t`."""
        ...


class HeardSource(Protocol):
    """The rehearsal's speech: what the recogniser has heard by each sim time."""

    def heard_until(self, t: float) -> list[Heard]:
        """Phrases whose utterances ended by `t`, each once."""
        ...


class ControlOutputLike(Protocol):
    """What the controller returns each frame: the speeds and its inner state for the debug overlay."""

    @property
    def speed(self) -> SpeedCommand: ...

    @property
    def debug(self) -> Any: ...


class FramingController(Protocol):
    """The controller: one update per frame (and, if it has `tick`, one evaluation per gimbal tick)."""

    def update(
        self, t: float, request: ControlRequest, observation: FrameObservation, telemetry: Telemetry
    ) -> ControlOutputLike:
        """Speeds for now from the request, the tracker's observation and the gimbal telemetry."""
        ...


TickHook = Callable[[float, Telemetry], SpeedCommand | None]


class SimGimbal(Protocol):
    """A gimbal the simulator can advance: in sim time (stepped emulator) or in real time (pty)."""

    def set_speed(self, command: SpeedCommand) -> None:
        """Hold these speeds from now on."""
        ...

    def latest(self) -> Telemetry:
        """The newest telemetry sample."""
        ...

    async def advance(self, seconds: float, on_tick: TickHook | None = None) -> list[Telemetry]:
        """Let `seconds` pass, calling `on_tick(seconds since, telemetry)` at each control tick after the
        first (a returned command is held from then on); the telemetry produced meanwhile, oldest first."""
        ...


Enroller = Callable[[WorldFrame, Frame, CropView, Mapping[str, Box | None]], Mapping[str, Box]]
"""Given a world frame, its crop, the crop placement and the actors enrolled so far with their latest
boxes, the actors to enroll now (crop-pixel boxes)."""


@dataclass(frozen=True, slots=True)
class FrameContext:
    """Everything known about one simulated frame, for rendering and the per-frame log."""

    index: int
    t: float
    image: Frame
    view: CropView
    telemetry: Telemetry
    observation: FrameObservation
    request: ControlRequest
    command: SpeedCommand
    debug: Any
    behavior: str
    cue: str
    truth: Box | None
    enrolled: tuple[str, ...]


@dataclass
class SimResult:
    """What a run produced: one record per frame and every gimbal telemetry tick."""

    records: list[FrameRecord] = field(default_factory=list)
    ticks: list[tuple[Telemetry, SpeedCommand]] = field(default_factory=list)
    enrolled: list[str] = field(default_factory=list)
    heard: list[Heard] = field(default_factory=list)
    exact: list[tuple[float, float, float]] = field(default_factory=list)  # (t, yaw, pitch) per tick


def yaw_pitch(telemetry: Telemetry) -> tuple[float, float]:
    """The camera's (yaw, pitch) in degrees from the IMU angles (roll, pitch, yaw)."""
    return telemetry.imu_angles[2], telemetry.imu_angles[1]


async def run_loop(
    frames: Iterable[WorldFrame],
    fps: float,
    camera: VirtualCamera,
    pipeline: FramePipeline,
    runner: RequestSource,
    controller: FramingController,
    gimbal: SimGimbal,
    enroller: Enroller,
    truth_actor: str | None = None,
    on_frame: Callable[[FrameContext], None] | None = None,
    result: SimResult | None = None,
    speech: HeardSource | None = None,
) -> SimResult:
    """Run the loop once per world frame, 1/fps of sim time apart; the truth box is `truth_actor`'s.

    `result`, when given, is filled in as the loop goes, so the caller keeps it when the loop is cancelled.
    """
    result = result if result is not None else SimResult()
    enrolled = result.enrolled
    known: dict[str, Box | None] = {}
    previous_behavior: str | None = None
    period = 1.0 / fps
    first: int | None = None
    for world in frames:
        first = world.index if first is None else first
        t = (world.index - first) * period
        telemetry = gimbal.latest()
        view = camera.view(*yaw_pitch(telemetry))
        image = camera.crop(world.image, view)
        for actor, box in enroller(world, image, view, known).items():
            if actor in enrolled:
                continue
            try:
                pipeline.enroll(actor, image, box, t)
            except DataError as exc:  # no detection fits the box in this frame: try the next one
                log.info("frame %d: cannot enroll %s yet: %s", world.index, actor, exc)
                continue
            enrolled.append(actor)
            known[actor] = box
        observation = pipeline.process(image, t)
        known.update({a: observation.actor(a).box for a in enrolled})
        for heard in speech.heard_until(t) if speech is not None else ():
            log.info("t %.2f s: heard %r", t, heard.phrase)
            result.heard.append(heard)
            runner.hear(t, heard.phrase)
        request = runner.request(t, observation, telemetry)
        output = controller.update(t, request, observation, telemetry)
        gimbal.set_speed(output.speed)
        behavior, cue = runner.status()
        truth = None if world.truth is None else camera.world_to_crop(world.truth, view)
        result.records.append(
            FrameRecord(
                t=t,
                crop_size=camera.crop_size,
                truth={truth_actor: truth} if truth_actor else {},
                targets=_in_guide_frame(request, getattr(output.debug, "scale", (1.0, 1.0))),
                camera_deg=yaw_pitch(telemetry),
                behavior_started=behavior != previous_behavior,
                transition_s=request.transition_s,
            )
        )
        previous_behavior = behavior
        if on_frame is not None:
            on_frame(
                FrameContext(
                    world.index,
                    t,
                    image,
                    view,
                    telemetry,
                    observation,
                    request,
                    output.speed,
                    output.debug,
                    behavior,
                    cue,
                    truth,
                    tuple(enrolled),
                )
            )
        between = _BetweenFrames(controller, t, output.speed)
        samples = await gimbal.advance(period, between)
        for k, sample in enumerate(samples):
            result.ticks.append((sample, between.held[min(k, len(between.held) - 1)]))
        exact = getattr(gimbal, "exact_angles", None)
        if exact is not None:
            result.exact.extend(exact())
    return result


class _BetweenFrames:
    """The controller's `tick` (if it has one) at each gimbal tick after a frame; the speed each tick held."""

    def __init__(self, controller: FramingController, t: float, first: SpeedCommand) -> None:
        self._tick = getattr(controller, "tick", None)
        self._t = t
        self.held = [first]

    def __call__(self, since: float, sample: Telemetry) -> SpeedCommand | None:
        out = self._tick(self._t + since, sample) if self._tick is not None else None
        self.held.append(self.held[-1] if out is None else out.speed)
        return None if out is None else out.speed


def _in_guide_frame(request: ControlRequest, scale: tuple[float, float]) -> tuple[FramingTarget, ...]:
    """The request's framing targets (star-frame fractions) in the guide crop's fractions, for metrics."""
    if request.kind != "frame":
        return ()
    return tuple(
        FramingTarget(t.actor, scale_point(t.at, scale), scale_radii(t.leniency, scale))
        for t in request.targets
    )
