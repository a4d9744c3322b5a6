"""Replayed guide cameras: an image folder or a video file at a given rate on the clock, and a fake."""

from __future__ import annotations

from collections.abc import AsyncIterator, Iterable, Iterator, Sequence
from pathlib import Path

import cv2
import numpy as np

from lookout.camera.base import CameraFrame
from lookout.camera.opencv import OpenCVCamera
from lookout.errors import CameraError, DataError
from lookout.runtime.clock import Clock, MonotonicClock
from lookout.vision.base import Frame

IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp"})
VIDEO_SUFFIXES = frozenset({".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mjpeg", ".mjpg"})


async def paced(images: Iterable[Frame], clock: Clock, fps: float) -> AsyncIterator[CameraFrame]:
    """Yield image i at clock time t0 + i / fps, where t0 is when the first one is asked for."""
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    t0 = clock.now()
    for i, image in enumerate(images):
        due = t0 + i / fps
        await clock.sleep(due - clock.now())
        yield CameraFrame(due, image)


class FolderCamera:
    """Replays the images of a folder in name order at `fps`, looping when asked."""

    def __init__(
        self, folder: Path, clock: Clock | None = None, fps: float = 30.0, loop: bool = False
    ) -> None:
        self.folder = Path(folder)
        self.name = f"image folder {self.folder}"
        self._clock = clock or MonotonicClock()
        self.fps = fps
        self._loop = loop
        if not self.folder.is_dir():
            raise CameraError(f"cannot open {self.name}: not a folder")
        self.files = sorted(p for p in self.folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            kinds = "/".join(sorted(IMAGE_SUFFIXES))
            raise CameraError(f"cannot open {self.name}: it holds no {kinds} images")

    def frames(self) -> AsyncIterator[CameraFrame]:
        """Every image once (forever when looping), paced at `fps`; DataError naming an unreadable file."""
        return paced(self._read(), self._clock, self.fps)

    def _read(self) -> Iterator[Frame]:
        while True:
            for path in self.files:
                image = cv2.imread(str(path), cv2.IMREAD_COLOR)
                if image is None:
                    raise DataError(f"{path}: not a readable image")
                yield np.asarray(image, dtype=np.uint8)
            if not self._loop:
                return


class VideoFileCamera:
    """Replays a video file at `fps` (default: the file's own rate), looping when asked."""

    def __init__(self, path: Path, clock: Clock | None = None, fps: float | None = None, loop: bool = False):
        self.path = Path(path)
        self.name = f"video {self.path}"
        self._clock = clock or MonotonicClock()
        self._loop = loop
        if not self.path.is_file():
            raise CameraError(f"cannot open {self.name}: no such file")
        capture = cv2.VideoCapture(str(self.path))
        try:
            if not capture.isOpened():
                raise CameraError(f"cannot open {self.name}: OpenCV cannot decode it")
            native = capture.get(cv2.CAP_PROP_FPS)
        finally:
            capture.release()
        self.fps = fps or (native if native and native > 0 else 30.0)

    def frames(self) -> AsyncIterator[CameraFrame]:
        """Every frame (forever when looping), paced at `fps`."""
        return paced(self._read(), self._clock, self.fps)

    def _read(self) -> Iterator[Frame]:
        while True:
            capture = cv2.VideoCapture(str(self.path))
            try:
                count = 0
                while True:
                    ok, image = capture.read()
                    if not ok or image is None:
                        break
                    count += 1
                    yield np.asarray(image, dtype=np.uint8)
            finally:
                capture.release()
            if not self._loop or count == 0:
                return


class FakeCamera:
    """Yields given images at `fps` on the clock, then raises `error` (e.g. a CameraError) if given."""

    def __init__(
        self,
        images: Sequence[Frame],
        clock: Clock,
        fps: float = 30.0,
        error: Exception | None = None,
        name: str = "fake camera",
    ) -> None:
        self.images = images
        self.name = name
        self._clock = clock
        self.fps = fps
        self._error = error

    async def frames(self) -> AsyncIterator[CameraFrame]:
        """The images, then the error."""
        async for frame in paced(self.images, self._clock, self.fps):
            yield frame
        if self._error is not None:
            raise self._error


def open_camera(
    source: str | int, clock: Clock | None = None, fps: float | None = None
) -> OpenCVCamera | FolderCamera | VideoFileCamera:
    """The camera a source names: an image folder, a video file, else a device index, path or URL."""
    if isinstance(source, str):
        path = Path(source)
        if path.is_dir():
            return FolderCamera(path, clock, fps or 30.0)
        if path.suffix.lower() in VIDEO_SUFFIXES and path.is_file():
            return VideoFileCamera(path, clock, fps)
        if source.isdigit():
            source = int(source)
    return OpenCVCamera(source, clock, fps=fps)
