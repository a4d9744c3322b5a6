"""Perception for the daemon: camera frames through the pipelined tracker, with one-frame enrollment."""

from __future__ import annotations

import asyncio
import logging
import math
from collections import deque
from collections.abc import AsyncIterator
from concurrent.futures import Executor
from dataclasses import dataclass, replace

from lookout.camera.base import CameraFrame
from lookout.errors import DataError
from lookout.observations import Box, FrameObservation
from lookout.settings import Settings
from lookout.tracking.async_pipeline import AsyncTrackingPipeline
from lookout.tracking.config import TrackerConfig
from lookout.tracking.enrollment import Point
from lookout.tracking.pipeline import TrackingPipeline, embedder_kind, frame_size
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Detector, Embedder, Frame, reserve_memory
from lookout.vision.roi import pass_budget

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class EnrollRequest:
    """Enroll `actor` (of `kind`) on the next frame from a box, a point, or (neither) the detection nearest
    the frame centre; `done` gets the enrolled box."""

    actor: str
    box: Box | None
    point: Point | None
    kind: str
    done: asyncio.Future[Box]


class Perception:
    """Tracks the frames it is given, detecting frame n+1 while frame n is associated, in `executor`."""

    def __init__(self, pipeline: TrackingPipeline, executor: Executor, overlap: bool = True) -> None:
        self.pipeline = pipeline
        self._executor = executor
        self._async = AsyncTrackingPipeline(pipeline, executor, overlap)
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

    async def enroll(
        self, actor: str, box: Box | None, point: Point | None, kind: str, timeout_s: float
    ) -> Box:
        """The box enrolled on the next frame (see request_enroll); TimeoutError, the request withdrawn,
        when no frame came within `timeout_s`."""
        done = self.request_enroll(actor, box, point, kind)
        done.add_done_callback(lambda f: f.cancelled() or f.exception())  # no "never retrieved" if abandoned
        try:
            return await asyncio.wait_for(asyncio.shield(done), timeout_s)
        except TimeoutError:
            done.cancel()
            raise

    async def track(
        self, frames: AsyncIterator[CameraFrame]
    ) -> AsyncIterator[tuple[CameraFrame, FrameObservation]]:
        """Each frame with its observation, in order; enrollments run between frames."""
        taken: deque[CameraFrame] = deque()

        async def images() -> AsyncIterator[tuple[float, Frame]]:
            last_t = -math.inf
            async for frame in frames:
                if not frame.t > last_t:  # the tracker's durations need increasing frame times
                    log.warning("skipped a frame at t=%s s, not after the last one (%s s)", frame.t, last_t)
                    continue
                last_t = frame.t
                self.latest = frame
                await self._enroll_pending(frame)
                taken.append(frame)
                yield frame.t, frame.image

        async for actors in self._async.track(images()):
            frame = taken.popleft()
            yield frame, FrameObservation(frame.t, frame_size(frame.image), actors)

    async def _enroll_pending(self, frame: CameraFrame) -> None:
        while self._requests:
            req = self._requests.popleft()
            if req.done.done():  # the caller gave up waiting
                continue
            try:
                if req.box is None and req.point is None:
                    req = replace(req, box=await self._nearest_centre(frame, req.kind))
                box = await self._async.enroll(
                    frame.image, req.actor, box=req.box, point=req.point, kind=req.kind, t=frame.t
                )
            except Exception as exc:
                req.done.set_exception(exc)
                continue
            self.enrolled[req.actor] = box
            req.done.set_result(box)

    async def _nearest_centre(self, frame: CameraFrame, kind: str) -> Box:
        """The detection of `kind` whose centre is nearest the frame centre; DataError when none."""
        detections = await asyncio.get_running_loop().run_in_executor(
            self._executor, self.pipeline.detector.detect, frame.image
        )
        w, h = frame_size(frame.image)
        found = [d.box for d in detections if d.label == kind]
        if not found:
            raise DataError(f"no {kind} detected in the frame to enroll")
        return min(found, key=lambda b: math.hypot(b[0] + b[2] / 2 - w / 2, b[1] + b[3] / 2 - h / 2))

    def fail_pending(self, error: Exception) -> None:
        """Fail every queued enrollment with `error` (the camera or the daemon stopped)."""
        while self._requests:
            req = self._requests.popleft()
            if not req.done.done():
                req.done.set_exception(error)


def check_enrollment(actor: str, box: Box | None, point: Point | None) -> None:
    """DataError naming what is wrong with an enrollment request: both given, not finite, no area."""
    if box is not None and point is not None:
        raise DataError(f"enroll {actor}: give a box or a point, not both")
    values = box if box is not None else point or ()
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
        raise DataError(f"enroll {actor}: {values} is not a finite box or point")
    if box is not None and (box[2] <= 0 or box[3] <= 0):
        raise DataError(f"enroll {actor}: box {box} has no area (x, y, w, h with w, h > 0)")


def load_detector(settings: Settings) -> Detector:
    """The configured detector (imported late: onnxruntime loads only when the daemon starts)."""
    from lookout.vision.factory import load_detector as load

    return load(settings)


def load_embedder(settings: Settings, kind: str | None) -> Embedder:
    """The appearance embedder `kind` (None: the settings' vision.embedder)."""
    from lookout.vision.factory import load_embedder as load

    return load(settings, kind)


async def build_perception(
    settings: Settings,
    executor: Executor,
    embedder_name: str | None,
    detector: Detector | None = None,
    embedder: Embedder | None = None,
    tracker: Tracker | None = None,
) -> Perception:
    """The daemon's perception: the given parts, else the configured models (loaded off the event loop)
    and LookOut's tracker with the appearance gates of the embedder's kind."""
    found = detector if detector is not None else await asyncio.to_thread(load_detector, settings)
    looks: Embedder = (
        embedder if embedder is not None else await asyncio.to_thread(load_embedder, settings, embedder_name)
    )
    # Memory for the largest batches now: a long run's resident size must not climb each time a frame
    # first needs more regions or embeddings than any before it.
    await asyncio.to_thread(reserve_memory, found)
    await asyncio.to_thread(reserve_memory, looks)
    if tracker is None:
        config = TrackerConfig.for_embedder(embedder_kind(looks), roi_scale=settings.vision.roi_scale)
        tracker = Tracker(config)
    pipeline = TrackingPipeline(found, looks, tracker, budget=pass_budget(settings.vision))  # type: ignore[arg-type]
    return Perception(pipeline, executor, settings.vision.overlap)
