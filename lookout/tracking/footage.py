"""Frames and ground-truth boxes from a single-target folder, a MOTChallenge folder or a video file."""

from __future__ import annotations

import csv
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from lookout.errors import DataError
from lookout.observations import Box
from lookout.vision.base import Frame

Layout = Literal["single", "mot", "video"]
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")


@dataclass(frozen=True)
class Footage:
    """One sequence; `truth[i]` is the target's 0-based box in frame i, or None while it is hidden."""

    path: Path
    layout: Layout
    files: list[Path] = field(default_factory=list)
    truth: list[Box | None] | None = None

    @classmethod
    def open(cls, path: Path) -> Footage:
        """Recognise the layout of `path`; DataError naming the path when it is none of them."""
        if path.is_file():
            return cls(path, "video")
        if (path / "annotations.csv").is_file():
            files, truth = _read_single(path)
            return cls(path, "single", files, truth)
        if (path / "img1").is_dir():
            return cls(path, "mot", _images(path / "img1"), _read_mot_first_identity(path))
        if not path.exists():
            raise DataError(f"{path}: no such file or folder")
        raise DataError(f"{path}: not a video, a folder with annotations.csv, or a MOT folder with img1/")

    def frames(self) -> Iterator[Frame]:
        """The frames in order, as BGR arrays."""
        if self.layout == "video":
            capture = cv2.VideoCapture(str(self.path))
            if not capture.isOpened():
                raise DataError(f"{self.path}: cannot open as a video")
            try:
                while True:
                    ok, frame = capture.read()
                    if not ok:
                        return
                    yield np.ascontiguousarray(frame, dtype=np.uint8)
            finally:
                capture.release()
        for file in self.files:
            image = cv2.imread(str(file), cv2.IMREAD_COLOR)
            if image is None:
                raise DataError(f"{file}: cannot read the image")
            yield np.asarray(image, dtype=np.uint8)

    def first_box(self) -> Box | None:
        """The target's first annotated box, if any."""
        return next((b for b in self.truth or [] if b is not None), None)


def _images(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise DataError(f"{folder}: no images")
    return files


def _read_single(path: Path) -> tuple[list[Path], list[Box | None]]:
    files: list[Path] = []
    truth: list[Box | None] = []
    table = path / "annotations.csv"
    with table.open(newline="") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            try:
                files.append(path / row["file"])
                if not int(row["present"]):
                    truth.append(None)
                    continue
                box = (float(row["x"]) - 1, float(row["y"]) - 1, float(row["w"]), float(row["h"]))
                truth.append(box if box[2] > 0 and box[3] > 0 else None)
            except (KeyError, ValueError) as exc:
                raise DataError(f"{table}:{line}: bad annotation row: {exc}") from exc
    if not files:
        raise DataError(f"{table}: no annotated frames")
    return files, truth


def _read_mot_first_identity(path: Path) -> list[Box | None] | None:
    """Boxes of the identity first listed in frame 1 of gt/gt.txt (0-based), when a gt file exists."""
    gt = path / "gt" / "gt.txt"
    if not gt.is_file():
        return None
    rows = np.loadtxt(gt, delimiter=",", ndmin=2)
    if rows.size == 0:
        return None
    frames = len(_images(path / "img1"))
    first = rows[rows[:, 0] == rows[:, 0].min()]
    identity = first[0, 1]
    truth: list[Box | None] = [None] * frames
    for r in rows[rows[:, 1] == identity]:
        k = int(r[0]) - 1
        if 0 <= k < frames:
            truth[k] = (r[2] - 1, r[3] - 1, r[4], r[5])
    return truth
