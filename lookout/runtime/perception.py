"""Perception for the daemon: camera frames through the pipelined tracker, with one-frame enrollment."""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import AsyncIterator
from concurrent.futures import Executor
from dataclasses import dataclass

from lookout.camera.base import CameraFrame
from lookout.observations import Box, FrameObservation
from lookout.tracking.async_pipeline import AsyncTrackingPipeline
from lookout.tracking.pipeline import TrackingPipeline, frame_size
from lookout.tracking.tracker import Point
from lookout.vision.base import Frame


@dataclass(frozen=True, slots=True)
class EnrollRequest:
    """Enroll `actor` (of `kind`) on the next frame from a box or a point; `done` gets the enrolled box."""

    actor: str
    box: Box | None
    point: Point | None
    kind: str
    done: asyncio.Future[Box]


class Perception:
    """Tracks the frames it is given, detecting frame n+1 while frame n is associated, in `executor`."""

    def __init__(self, pipeline: TrackingPipeline, executor: Executor) -> None:
        self.pipeline = pipeline
        self._async = AsyncTrackingPipeline(pipeline, executor)
        self._requests: deque[EnrollRequest] = deque()
        self.latest: CameraFrame | None = None
        self.enrolled: dict[str, Box] = {}

    def request_enroll(
        self, actor: str, box: Box | None = None, point: Point | None = None, kind: str = "person"
    ) -> asyncio.Future[Box]:
        """Queue an enrollment on the next frame; the future gets the enrolled box or the error."""
        done: asyncio.Future[Box] = asyncio.get_running_loop().create_future()
        self._requests.append(EnrollRequest(actor, box, point, kind, done))
        return done

    async def track(
        self, frames: AsyncIterator[CameraFrame]
    ) -> AsyncIterator[tuple[CameraFrame, FrameObservation]]:
        """Each frame with its observation, in order; enrollments run between frames."""
        taken: deque[CameraFrame] = deque()

        async def images() -> AsyncIterator[Frame]:
            async for frame in frames:
                self.latest = frame
                await self._enroll_pending(frame)
                taken.append(frame)
                yield frame.image

        async for actors in self._async.track(images()):
            frame = taken.popleft()
            yield frame, FrameObservation(frame.t, frame_size(frame.image), actors)

    async def _enroll_pending(self, frame: CameraFrame) -> None:
        while self._requests:
            req = self._requests.popleft()
            if req.done.done():  # the caller gave up waiting
                continue
            try:
                box = await self._async.enroll(
                    frame.image, req.actor, box=req.box, point=req.point, kind=req.kind
                )
            except Exception as exc:
                req.done.set_exception(exc)
                continue
            self.enrolled[req.actor] = box
            req.done.set_result(box)

    def fail_pending(self, error: Exception) -> None:
        """Fail every queued enrollment with `error` (the camera or the daemon stopped)."""
        while self._requests:
            req = self._requests.popleft()
            if not req.done.done():
                req.done.set_exception(error)
