"""Async adapter: the tracking pipeline's stages in an executor, detection of the next frame overlapping
the embedding and association of the current one."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterable, AsyncIterator
from concurrent.futures import Executor, ThreadPoolExecutor
from types import TracebackType

from lookout.observations import ActorObservation, Box, Detection
from lookout.tracking.pipeline import DetectionPlan, StageTimes, TrackingPipeline, frame_size
from lookout.vision.base import Frame

Observations = dict[str, ActorObservation]
TimedFrame = tuple[float, Frame]
"""A frame and the time (seconds) it was taken."""


class AsyncTrackingPipeline:
    """Never blocks the event loop: every stage runs in `executor` (own two-thread pool by default).

    With `overlap` off, `track` detects each frame only after the previous one is associated."""

    def __init__(
        self, pipeline: TrackingPipeline, executor: Executor | None = None, overlap: bool = True
    ) -> None:
        self.pipeline = pipeline
        self.overlap = overlap
        self._own = executor is None
        self._executor = executor or ThreadPoolExecutor(max_workers=2, thread_name_prefix="lookout-track")
        self.last_times = StageTimes(0.0, 0.0, 0.0, 0, 0)

    async def __aenter__(self) -> AsyncTrackingPipeline:
        return self

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        """Shut down the executor if this adapter created it."""
        if self._own:
            self._executor.shutdown(wait=True)

    async def step(self, frame: Frame, t: float) -> Observations:
        """Track the frame taken at time `t` (all stages in the executor, one after the other)."""
        loop = asyncio.get_running_loop()
        out = await loop.run_in_executor(self._executor, self.pipeline.step, frame, t)
        self.last_times = self.pipeline.last_times
        return out

    async def enroll(self, frame: Frame, actor: str, **where: object) -> Box:
        """TrackingPipeline.enroll in the executor (keywords box=, point=, kind=, t=)."""
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(
            self._executor,
            lambda: self.pipeline.enroll(frame, actor, **where),  # type: ignore[arg-type]
        )

    async def track(self, frames: AsyncIterable[TimedFrame]) -> AsyncIterator[Observations]:
        """One observation dict per (time, frame), in order; with `overlap`, frame n+1 is detected while
        frame n is associated.

        The detection plan (regions of interest) for frame n+1 comes from the tracker state after frame
        n-1 (after frame n without overlap).
        """
        loop = asyncio.get_running_loop()
        plan: DetectionPlan | None = None
        pending: tuple[TimedFrame, asyncio.Future[tuple[list[Detection], float]]] | None = None
        try:
            async for t, frame in frames:
                size = frame_size(frame)
                if plan is None:
                    plan = self.pipeline.plan(size)
                previous = pending
                pending = ((t, frame), loop.run_in_executor(self._executor, self._detect, frame, plan))
                if not self.overlap:
                    previous, pending = pending, None
                if previous is not None:
                    out, plan = await self._finish(*previous)
                    yield out
            if pending is not None:
                out, _ = await self._finish(*pending)
                pending = None
                yield out
        finally:
            if pending is not None:
                await asyncio.wait([pending[1]])

    def _detect(self, frame: Frame, plan: DetectionPlan) -> tuple[list[Detection], float]:
        start = time.perf_counter()
        detections = self.pipeline.detect(frame, plan)
        return detections, (time.perf_counter() - start) * 1e3

    async def _finish(
        self, timed: TimedFrame, detecting: asyncio.Future[tuple[list[Detection], float]]
    ) -> tuple[Observations, DetectionPlan]:
        detections, detect_ms = await detecting
        loop = asyncio.get_running_loop()
        out, plan = await loop.run_in_executor(self._executor, self._associate, timed, detections)
        t = self.pipeline.last_times
        self.last_times = StageTimes(detect_ms, t.embed_ms, t.associate_ms, t.detections, t.embedded)
        return out, plan

    def _associate(
        self, timed: TimedFrame, detections: list[Detection]
    ) -> tuple[Observations, DetectionPlan]:
        t, frame = timed
        out = self.pipeline.associate(frame, detections, t)
        return out, self.pipeline.plan(frame_size(frame))
