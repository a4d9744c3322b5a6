"""Find and load benchmark sequences: single-target folders and MOTChallenge folders.

Ground truth is converted to the detector's convention on load: 0-based pixel coordinates, so the
OTB/MOT 1-based top-left (1, 1) becomes (0, 0); widths and heights are unchanged.
"""

from __future__ import annotations

import configparser
import csv
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2

from lookout.errors import DataError
from lookout.observations import Box

SINGLE_ANNOTATIONS = "annotations.csv"
SINGLE_COLUMNS = ("frame", "file", "x", "y", "w", "h", "present", "clipped")
SINGLE_ACTOR = "target"
MOT_PEDESTRIAN = 1


@dataclass(frozen=True, slots=True)
class Sequence:
    """Frames of one sequence and, per enrolled actor, its box in each frame (None while hidden)."""

    name: str
    kind: Literal["single", "mot"]
    frames: tuple[Path, ...]
    frame_size: tuple[int, int]
    actors: dict[str, tuple[Box | None, ...]]

    def __len__(self) -> int:
        return len(self.frames)

    def scored_frames(self) -> int:
        """Frames scored per actor: all but the first (the enrollment frame), summed over actors."""
        return (len(self.frames) - 1) * len(self.actors)


def discover(root: Path) -> list[Path]:
    """Every sequence folder under `root` (or `root` itself, following links), in name order."""
    if not root.is_dir():
        raise DataError(f"{root}: no such folder of sequences")
    found: list[Path] = []
    for folder, _dirs, files in os.walk(root, followlinks=True):
        here = Path(folder)
        if SINGLE_ANNOTATIONS in files or ("seqinfo.ini" in files and (here / "gt" / "gt.txt").is_file()):
            found.append(here)
    if not found:
        raise DataError(f"{root}: no sequence found ({SINGLE_ANNOTATIONS} or MOTChallenge seqinfo.ini)")
    return sorted(found)


def load(folder: Path, root: Path | None = None) -> Sequence:
    """Load a single-target or MOTChallenge sequence; its name is its path below `root`."""
    name = folder.relative_to(root).as_posix() if root is not None and folder != root else folder.name
    if (folder / SINGLE_ANNOTATIONS).is_file():
        return _load_single(folder, name)
    if (folder / "seqinfo.ini").is_file():
        return _load_mot(folder, name)
    raise DataError(f"{folder}: neither {SINGLE_ANNOTATIONS} nor seqinfo.ini found")


def load_all(root: Path) -> list[Sequence]:
    """Load every sequence found under `root`."""
    return [load(folder, root) for folder in discover(root)]


def _image_size(path: Path) -> tuple[int, int]:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise DataError(f"{path}: cannot read image")
    return (int(image.shape[1]), int(image.shape[0]))


def _load_single(folder: Path, name: str) -> Sequence:
    path = folder / SINGLE_ANNOTATIONS
    frames: list[Path] = []
    truth: list[Box | None] = []
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != SINGLE_COLUMNS:
            raise DataError(f"{path}:1: expected header {','.join(SINGLE_COLUMNS)}, got {header}")
        for line, row in enumerate(reader, start=2):
            frames.append(folder / row[1])
            truth.append(_single_row(path, line, row, len(frames)))
    if not frames:
        raise DataError(f"{path}: no annotated frames")
    if truth[0] is None:
        raise DataError(f"{path}:2: the target must be visible in the first (enrollment) frame")
    for frame in frames:
        if not frame.is_file():
            raise DataError(f"{path}: frame file {frame} is missing")
    return Sequence(name, "single", tuple(frames), _image_size(frames[0]), {SINGLE_ACTOR: tuple(truth)})


def _single_row(path: Path, line: int, row: list[str], expected: int) -> Box | None:
    if len(row) != len(SINGLE_COLUMNS):
        raise DataError(f"{path}:{line}: expected {len(SINGLE_COLUMNS)} columns, got {len(row)}")
    try:
        if int(row[0]) != expected:
            raise DataError(f"{path}:{line}: frame {row[0]} out of order (expected {expected})")
        if row[6].strip() == "0":
            return None
        x, y, w, h = (float(v) for v in row[2:6])
    except ValueError as exc:
        raise DataError(f"{path}:{line}: {exc}") from exc
    if w <= 0 or h <= 0:
        raise DataError(f"{path}:{line}: box of a present target must have positive size")
    return (x - 1.0, y - 1.0, w, h)


def _load_mot(folder: Path, name: str) -> Sequence:
    info = configparser.ConfigParser()
    info.read(folder / "seqinfo.ini")
    try:
        section = info["Sequence"]
        image_dir = folder / section.get("imDir", "img1")
        ext = section.get("imExt", ".jpg")
        size = (int(section["imWidth"]), int(section["imHeight"]))
    except (KeyError, ValueError) as exc:
        raise DataError(f"{folder / 'seqinfo.ini'}: {exc}") from exc
    frames = tuple(sorted(image_dir.glob(f"*{ext}")))
    if not frames:
        raise DataError(f"{image_dir}: no {ext} frames")
    boxes: dict[str, dict[int, Box]] = {}
    for frame, actor, box in _mot_rows(folder / "gt" / "gt.txt"):
        if frame <= len(frames):
            boxes.setdefault(actor, {})[frame] = box
    actors = {
        actor: tuple(per.get(i) for i in range(1, len(frames) + 1))
        for actor, per in sorted(boxes.items(), key=lambda kv: int(kv[0]))
        if 1 in per
    }
    if not actors:
        raise DataError(f"{folder}: no pedestrian is visible in the first frame")
    return Sequence(name, "mot", frames, size, actors)


def _mot_rows(path: Path) -> Iterator[tuple[int, str, Box]]:
    with path.open(newline="") as handle:
        for line, row in enumerate(csv.reader(handle), start=1):
            if not row:
                continue
            try:
                frame, actor = int(row[0]), str(int(row[1]))
                x, y, w, h = (float(v) for v in row[2:6])
                consider = int(row[6]) if len(row) > 6 else 1
                label = int(row[7]) if len(row) > 7 else MOT_PEDESTRIAN
            except (ValueError, IndexError) as exc:
                raise DataError(f"{path}:{line}: {exc}") from exc
            if consider and label == MOT_PEDESTRIAN and w > 0 and h > 0:
                yield frame, actor, (x - 1.0, y - 1.0, w, h)
