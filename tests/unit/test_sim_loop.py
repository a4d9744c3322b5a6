"""The closed loop with simple stand-ins: a blob finder for the tracker, a P controller, an ideal gimbal."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from lookout.control.request import ControlRequest, FramingTarget
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.observations import ActorObservation, Box, FrameObservation, tracked_point
from lookout.sim.camera import CropView, VirtualCamera
from lookout.sim.footage import WorldFrame
from lookout.sim.loop import TickHook, run_loop
from lookout.sim.metrics import actor_metrics
from lookout.vision.base import Frame

WORLD = (1280, 720)


def _world(n: int) -> Iterator[WorldFrame]:
    for i in range(n):
        image = np.zeros((WORLD[1], WORLD[0], 3), np.uint8)
        x = 500 + 6 * i  # the actor walks right at 6 px per frame
        box = (float(x), 300.0, 20.0, 60.0)
        image[300:360, x : x + 20] = 255
        yield WorldFrame(i, image, box)


class BlobPipeline:
    """Finds the one bright blob in the crop."""

    def __init__(self) -> None:
        self.actor: str | None = None

    def enroll(self, actor: str, frame: Frame, box: Box, t: float) -> None:
        self.actor = actor

    def process(self, frame: Frame, t: float) -> FrameObservation:
        size = (frame.shape[1], frame.shape[0])
        assert self.actor is not None
        ys, xs = np.nonzero(frame[:, :, 0])
        if xs.size == 0:
            return FrameObservation(t, size, {self.actor: ActorObservation(self.actor, None, "lost")})
        box = (float(xs.min()), float(ys.min()), float(np.ptp(xs) + 1), float(np.ptp(ys) + 1))
        return FrameObservation(t, size, {self.actor: ActorObservation(self.actor, box)})


class FixedRunner:
    def __init__(self) -> None:
        self.req = ControlRequest("frame", (FramingTarget("a", (0.4, 0.5), (0.05, 0.05)),))

    def request(self, t: float, observation: FrameObservation, telemetry: Telemetry) -> ControlRequest:
        return self.req

    def status(self) -> tuple[str, str]:
        return "frame a", "none"

    def hear(self, t: float, phrase: str) -> None:
        pass


@dataclass
class Out:
    speed: SpeedCommand
    debug: object = None


class PController:
    def update(
        self, t: float, request: ControlRequest, observation: FrameObservation, telemetry: Telemetry
    ) -> Out:
        seen = observation.actor("a")
        if seen.box is None:
            return Out(SpeedCommand())
        px, py = tracked_point(seen.box, observation.frame_size)
        ax, ay = request.targets[0].at
        return Out(SpeedCommand(yaw_dps=60.0 * (px - ax), pitch_dps=60.0 * (py - ay)))


class IdealGimbal:
    def __init__(self) -> None:
        self.t = 0.0
        self.angles = (0.0, 0.0, 0.0)
        self.cmd = SpeedCommand()

    def set_speed(self, command: SpeedCommand) -> None:
        self.cmd = command

    def latest(self) -> Telemetry:
        return Telemetry(self.t, self.angles, self.angles)

    async def advance(self, seconds: float, on_tick: TickHook | None = None) -> list[Telemetry]:
        out = []
        for k in range(8):
            command = on_tick(k * seconds / 8, self.latest()) if on_tick is not None and k > 0 else None
            if command is not None:
                self.cmd = command
            self.t += seconds / 8
            r, p, y = self.angles
            self.angles = (r, p + self.cmd.pitch_dps * seconds / 8, y + self.cmd.yaw_dps * seconds / 8)
            out.append(self.latest())
        return out


async def test_loop_follows_a_walking_actor() -> None:
    camera = VirtualCamera(WORLD, 90.0, (640, 360))

    def enroller(
        world: WorldFrame, crop: Frame, view: CropView, known: Mapping[str, Box | None]
    ) -> dict[str, Box]:
        assert world.truth is not None
        return {"a": camera.world_to_crop(world.truth, view)}

    seen: list[int] = []
    result = await run_loop(
        _world(60),
        10.0,
        camera,
        BlobPipeline(),
        FixedRunner(),
        PController(),
        IdealGimbal(),
        enroller,
        truth_actor="a",
        on_frame=lambda ctx: seen.append(ctx.index),
    )
    assert seen == list(range(60))
    assert len(result.ticks) == 60 * 8
    m = actor_metrics(result.records, "a")
    assert m.visible_frames == 60
    assert m.in_frame_ratio == 1.0
    # a P controller lags a moving target, but the camera does turn right to follow it
    assert result.ticks[-1][0].imu_angles[2] > 10.0
    assert m.framing_error_mean < 0.1
    assert result.records[0].behavior_started
    assert not any(r.behavior_started for r in result.records[1:])
