"""Find and load benchmark sequences: single-target folders and MOTChallenge folders.

Ground truth is read by lookout.annotations: 0-based pixel coordinates, the detector's convention.
"""

from __future__ import annotations

import configparser
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import cv2

from lookout.annotations import MOT_PEDESTRIAN, SINGLE_ANNOTATIONS, fps_from_path, read_mot_gt, read_single
from lookout.errors import DataError
from lookout.observations import Box

SINGLE_ACTOR = "target"


@dataclass(frozen=True, slots=True)
class Sequence:
    """Frames of one sequence and, per enrolled actor, its box in each frame (None while hidden)."""

    name: str
    kind: Literal["single", "mot"]
    frames: tuple[Path, ...]
    frame_size: tuple[int, int]
    actors: dict[str, tuple[Box | None, ...]]
    fps: float
    """Frames per second: seqinfo.ini's frameRate, else the number before "fps" in the path, else 30."""

    def __len__(self) -> int:
        return len(self.frames)

    def time(self, i: int) -> float:
        """The time (seconds) of frame i, the first frame at 0."""
        return i / self.fps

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


def load_all(root: Path, fps: float | None = None) -> list[Sequence]:
    """Load every sequence found under `root`, each at its own rate or at `fps` when given."""
    found = [load(folder, root) for folder in discover(root)]
    if fps is None:
        return found
    if not fps > 0:
        raise DataError(f"the frame rate must be positive, got {fps}")
    return [replace(s, fps=fps) for s in found]


def _image_size(path: Path) -> tuple[int, int]:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise DataError(f"{path}: cannot read image")
    return (int(image.shape[1]), int(image.shape[0]))


def _load_single(folder: Path, name: str) -> Sequence:
    single = read_single(folder)
    if single.boxes[0] is None:
        raise DataError(
            f"{folder / SINGLE_ANNOTATIONS}:2: the target must be visible in the first (enrollment) frame"
        )
    size = _image_size(single.files[0])
    return Sequence(name, "single", single.files, size, {SINGLE_ACTOR: single.boxes}, fps_from_path(folder))


def _load_mot(folder: Path, name: str) -> Sequence:
    info = configparser.ConfigParser()
    info.read(folder / "seqinfo.ini")
    try:
        section = info["Sequence"]
        image_dir = folder / section.get("imDir", "img1")
        ext = section.get("imExt", ".jpg")
        size = (int(section["imWidth"]), int(section["imHeight"]))
        fps = float(section.get("frameRate", "0")) or fps_from_path(folder)
    except (KeyError, ValueError) as exc:
        raise DataError(f"{folder / 'seqinfo.ini'}: {exc}") from exc
    frames = tuple(sorted(image_dir.glob(f"*{ext}")))
    if not frames:
        raise DataError(f"{image_dir}: no {ext} frames")
    boxes: dict[str, dict[int, Box]] = {}
    for row in read_mot_gt(folder / "gt" / "gt.txt"):
        pedestrian = row.considered and row.label == MOT_PEDESTRIAN and row.box[2] > 0 and row.box[3] > 0
        if pedestrian and row.frame <= len(frames):
            boxes.setdefault(str(row.identity), {})[row.frame] = row.box
    actors = {
        actor: tuple(per.get(i) for i in range(1, len(frames) + 1))
        for actor, per in sorted(boxes.items(), key=lambda kv: int(kv[0]))
        if 1 in per
    }
    if not actors:
        raise DataError(f"{folder}: no pedestrian is visible in the first frame")
    return Sequence(name, "mot", frames, size, actors, fps)
