"""World footage for the simulator: an annotated sequence folder or any video file."""

from __future__ import annotations

import csv
import re
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from lookout.errors import DataError
from lookout.observations import Box
from lookout.vision.base import Frame

_FPS_IN_NAME = re.compile(r"(\d+)fps")
DEFAULT_SEQUENCE_FPS = 30.0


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
        table = folder / "annotations.csv"
        if not table.is_file():
            raise DataError(f"{folder}: not a sequence folder (no annotations.csv)")
        self._rows = _read_annotations(table)
        if not self._rows:
            raise DataError(f"{table}: no frames listed")
        first = cv2.imread(str(folder / self._rows[0][0]))
        if first is None:
            raise DataError(f"{folder / self._rows[0][0]}: cannot read image")
        self._folder = folder
        size = (first.shape[1], first.shape[0])
        super().__init__(folder.name, size, fps or _fps_from_path(folder), len(self._rows), True)

    def first_truth(self) -> tuple[int, Box]:
        """The index and world box of the first frame where the target is annotated as present."""
        for i, (_, box) in enumerate(self._rows):
            if box is not None:
                return i, box
        raise DataError(f"{self._folder}: the target is never present")

    def frames(self, limit: int | None = None) -> Iterator[WorldFrame]:
        """The frames in order with their annotated boxes (0-based pixels)."""
        for i, (name, box) in enumerate(self._rows[:limit]):
            image = cv2.imread(str(self._folder / name))
            if image is None:
                raise DataError(f"{self._folder / name}: cannot read image")
            yield WorldFrame(i, np.asarray(image, dtype=np.uint8), box)


class VideoFootage(Footage):
    """Any video file OpenCV can decode; no ground truth."""

    def __init__(self, path: Path, fps: float | None = None) -> None:
        capture = cv2.VideoCapture(str(path))
        try:
            if not capture.isOpened():
                raise DataError(f"{path}: cannot open video")
            size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
            rate = fps or float(capture.get(cv2.CAP_PROP_FPS)) or DEFAULT_SEQUENCE_FPS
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


def _fps_from_path(folder: Path) -> float:
    for part in reversed(folder.resolve().parts):
        match = _FPS_IN_NAME.search(part)
        if match:
            return float(match.group(1))
    return DEFAULT_SEQUENCE_FPS


def _read_annotations(table: Path) -> list[tuple[str, Box | None]]:
    rows: list[tuple[str, Box | None]] = []
    with table.open(newline="") as handle:
        reader = csv.DictReader(handle)
        required = {"file", "x", "y", "w", "h", "present"}
        if reader.fieldnames is None or not required <= set(reader.fieldnames):
            raise DataError(f"{table}: header must name {sorted(required)}")
        for line, row in enumerate(reader, start=2):
            try:
                present = row["present"].strip() == "1"
                box = (
                    (float(row["x"]) - 1.0, float(row["y"]) - 1.0, float(row["w"]), float(row["h"]))
                    if present
                    else None
                )
            except ValueError as exc:
                raise DataError(f"{table}:{line}: bad box ({exc})") from exc
            if box is not None and (box[2] <= 0 or box[3] <= 0):
                box = None
            rows.append((row["file"], box))
    return rows
