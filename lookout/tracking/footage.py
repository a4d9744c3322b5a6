"""Frames and ground-truth boxes from a single-target folder, a MOTChallenge folder or a video file."""

from __future__ import annotations

import configparser
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from lookout.annotations import DEFAULT_FPS, SINGLE_ANNOTATIONS, fps_from_path, read_mot_gt, read_single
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
    fps: float = DEFAULT_FPS
    """Frames per second: a video's own rate, a MOT folder's seqinfo.ini frameRate, else the number before
    "fps" in the path, else DEFAULT_FPS."""

    @classmethod
    def open(cls, path: Path) -> Footage:
        """Recognise the layout of `path`; DataError naming the path when it is none of them."""
        if path.is_file():
            return cls(path, "video", fps=_video_fps(path))
        if (path / SINGLE_ANNOTATIONS).is_file():
            annotations = read_single(path)
            return cls(path, "single", list(annotations.files), list(annotations.boxes), fps_from_path(path))
        if (path / "img1").is_dir():
            truth = _read_mot_first_identity(path)
            return cls(path, "mot", _images(path / "img1"), truth, mot_fps(path))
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


def with_fps(footage: Footage, fps: float | None) -> Footage:
    """`footage` at `fps` when given (DataError unless positive), else at its own rate."""
    if fps is None:
        return footage
    if not fps > 0:
        raise DataError(f"{footage.path}: the frame rate must be positive, got {fps}")
    return replace(footage, fps=fps)


def mot_fps(folder: Path) -> float:
    """A MOT folder's seqinfo.ini frameRate, else the rate its path names."""
    info = configparser.ConfigParser()
    info.read(folder / "seqinfo.ini")
    try:
        rate = float(info["Sequence"]["frameRate"])
    except (KeyError, ValueError):
        return fps_from_path(folder)
    return rate if rate > 0 else fps_from_path(folder)


def _video_fps(path: Path) -> float:
    capture = cv2.VideoCapture(str(path))
    try:
        rate = float(capture.get(cv2.CAP_PROP_FPS)) if capture.isOpened() else 0.0
    finally:
        capture.release()
    return rate if rate > 0 else fps_from_path(path)


def _images(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise DataError(f"{folder}: no images")
    return files


def _read_mot_first_identity(path: Path) -> list[Box | None] | None:
    """Boxes of the identity listed first in the earliest frame of gt/gt.txt (0-based), if gt exists."""
    gt = path / "gt" / "gt.txt"
    if not gt.is_file():
        return None
    rows = read_mot_gt(gt)
    if not rows:
        return None
    frames = len(_images(path / "img1"))
    start = min(r.frame for r in rows)
    identity = next(r.identity for r in rows if r.frame == start)
    truth: list[Box | None] = [None] * frames
    for r in rows:
        if r.identity == identity and 1 <= r.frame <= frames:
            truth[r.frame - 1] = r.box
    return truth
