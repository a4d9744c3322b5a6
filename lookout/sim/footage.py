"""World footage for the simulator: an annotated sequence folder or any video file."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from lookout.annotations import DEFAULT_FPS, SINGLE_ANNOTATIONS, fps_from_path, read_single
from lookout.errors import DataError
from lookout.observations import Box
from lookout.vision.base import Frame


@dataclass(frozen=True, slots=True)
class WorldFrame:
    """One world frame; `truth` is the annotated box in world pixels, None when the target is hidden."""

    index: int
    image: Frame
    truth: Box | None


class Footage(ABC):
    """A source of world frames at a fixed rate, with ground truth when annotated."""

    def __init__(self, name: str, size: tuple[int, int], fps: float, count: int, annotated: bool) -> None:
        self.name = name
        self.size = size
        self.fps = fps
        self.count = count
        self.annotated = annotated

    @abstractmethod
    def frames(self, limit: int | None = None) -> Iterator[WorldFrame]:
        """The frames in order, at most `limit` of them."""


class SequenceFootage(Footage):
    """A single-target sequence folder: img/ plus annotations.csv (OTB convention, 1-based pixels)."""

    def __init__(self, folder: Path, fps: float | None = None) -> None:
        if not (folder / SINGLE_ANNOTATIONS).is_file():
            raise DataError(f"{folder}: not a sequence folder (no {SINGLE_ANNOTATIONS})")
        self._annotations = read_single(folder)
        self._folder = folder
        first = _read_image(self._annotations.files[0])
        size = (first.shape[1], first.shape[0])
        super().__init__(folder.name, size, fps or fps_from_path(folder), len(self._annotations.files), True)

    def first_truth(self) -> tuple[int, Box]:
        """The index and world box of the first frame where the target is annotated as present."""
        for i, box in enumerate(self._annotations.boxes):
            if box is not None:
                return i, box
        raise DataError(f"{self._folder}: the target is never present")

    def frames(self, limit: int | None = None) -> Iterator[WorldFrame]:
        """The frames in order with their annotated boxes (0-based pixels)."""
        files, boxes = self._annotations.files[:limit], self._annotations.boxes[:limit]
        for i, (file, box) in enumerate(zip(files, boxes, strict=True)):
            yield WorldFrame(i, _read_image(file), box)


class VideoFootage(Footage):
    """Any video file OpenCV can decode; no ground truth."""

    def __init__(self, path: Path, fps: float | None = None) -> None:
        capture = cv2.VideoCapture(str(path))
        try:
            if not capture.isOpened():
                raise DataError(f"{path}: cannot open video")
            size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
            rate = fps or float(capture.get(cv2.CAP_PROP_FPS)) or DEFAULT_FPS
            count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        finally:
            capture.release()
        if size[0] <= 0 or size[1] <= 0:
            raise DataError(f"{path}: video has no frame size")
        self._path = path
        super().__init__(path.stem, size, rate, count, False)

    def frames(self, limit: int | None = None) -> Iterator[WorldFrame]:
        """The decoded frames in order."""
        capture = cv2.VideoCapture(str(self._path))
        try:
            i = 0
            while limit is None or i < limit:
                ok, image = capture.read()
                if not ok:
                    return
                yield WorldFrame(i, np.asarray(image, dtype=np.uint8), None)
                i += 1
        finally:
            capture.release()


def _read_image(path: Path) -> Frame:
    image = cv2.imread(str(path))
    if image is None:
        raise DataError(f"{path}: cannot read image")
    return np.asarray(image, dtype=np.uint8)
