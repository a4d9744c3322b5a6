"""The real guide camera: an OpenCV capture device (index, device path or stream URL)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import cv2

from lookout.camera.base import CameraFrame
from lookout.errors import CameraError
from lookout.runtime.clock import Clock, MonotonicClock


class OpenCVCamera:
    """A capture device read in a worker thread; `max_failed_reads` failed reads in a row: camera lost."""

    def __init__(
        self,
        source: int | str,
        clock: Clock | None = None,
        *,
        width: int | None = None,
        height: int | None = None,
        fps: float | None = None,
        max_failed_reads: int = 3,
    ) -> None:
        self.source = source
        self.name = f"camera {source!r}"
        self._clock = clock or MonotonicClock()
        self._width, self._height, self._fps = width, height, fps
        self._max_failed_reads = max_failed_reads

    async def frames(self) -> AsyncIterator[CameraFrame]:
        """Frames stamped when read; CameraError naming the device on open failure or loss."""
        loop = asyncio.get_running_loop()
        # One worker thread: the release queued at the end runs only after a read still in flight.
        executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="guide-camera")
        try:
            capture = await loop.run_in_executor(executor, self._open)
            try:
                failures = 0
                while True:
                    ok, image = await loop.run_in_executor(executor, capture.read)
                    t = self._clock.now()
                    if not ok or image is None:
                        failures += 1
                        if failures >= self._max_failed_reads:
                            raise CameraError(f"camera lost: {self.name} stopped delivering frames")
                        continue
                    failures = 0
                    yield CameraFrame(t, image)
            finally:
                executor.submit(capture.release)
        finally:
            executor.shutdown(wait=False)

    def _open(self) -> Any:
        capture = cv2.VideoCapture(self.source)
        if not capture.isOpened():
            capture.release()
            raise CameraError(f"cannot open {self.name}: no such device, file or stream, or it is busy")
        for prop, value in (
            (cv2.CAP_PROP_FRAME_WIDTH, self._width),
            (cv2.CAP_PROP_FRAME_HEIGHT, self._height),
            (cv2.CAP_PROP_FPS, self._fps),
        ):
            if value is not None:
                capture.set(prop, value)
        return capture
