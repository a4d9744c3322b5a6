"""Ground truth of the shared footage formats: single-target annotations.csv and MOTChallenge gt.txt.

Boxes come back 0-based: the OTB/MOT 1-based top-left (1, 1) becomes (0, 0); widths and heights are unchanged.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from lookout.errors import DataError
from lookout.observations import Box

SINGLE_ANNOTATIONS = "annotations.csv"
SINGLE_COLUMNS = ("frame", "file", "x", "y", "w", "h", "present", "clipped")
MOT_PEDESTRIAN = 1
DEFAULT_FPS = 30.0
"""The frame rate of footage that names none (a folder without a number before "fps" in its path)."""
_FPS_IN_NAME = re.compile(r"(\d+(?:\.\d+)?)fps")


def fps_from_path(path: Path) -> float:
    """The frame rate a path names (the number before "fps" in its deepest part that has one, as in
    uav123_10fps), else DEFAULT_FPS."""
    for part in reversed(path.resolve().parts):
        match = _FPS_IN_NAME.search(part)
        if match and float(match.group(1)) > 0:
            return float(match.group(1))
    return DEFAULT_FPS


@dataclass(frozen=True, slots=True)
class SingleTarget:
    """A single-target folder's frame files in order and the target's box in each (None while hidden)."""

    files: tuple[Path, ...]
    boxes: tuple[Box | None, ...]


@dataclass(frozen=True, slots=True)
class MotBox:
    """One gt.txt row: 1-based frame, identity, 0-based box, considered flag, class label and visibility."""

    frame: int
    identity: int
    box: Box
    considered: bool
    label: int
    visibility: float


def read_single(folder: Path) -> SingleTarget:
    """Read `folder`/annotations.csv; DataError naming file and line for a bad header or row."""
    path = folder / SINGLE_ANNOTATIONS
    files: list[Path] = []
    boxes: list[Box | None] = []
    with _open(path) as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != SINGLE_COLUMNS:
            raise DataError(f"{path}:1: expected header {','.join(SINGLE_COLUMNS)}, got {header}")
        for line, row in enumerate(reader, start=2):
            boxes.append(_single_row(path, line, row, len(files) + 1))
            files.append(folder / row[1])
    if not files:
        raise DataError(f"{path}: no annotated frames")
    for file in files:
        if not file.is_file():
            raise DataError(f"{path}: frame file {file} is missing")
    return SingleTarget(tuple(files), tuple(boxes))


def _single_row(path: Path, line: int, row: list[str], expected: int) -> Box | None:
    if len(row) != len(SINGLE_COLUMNS):
        raise DataError(f"{path}:{line}: expected {len(SINGLE_COLUMNS)} columns, got {len(row)}")
    try:
        if int(row[0]) != expected:
            raise DataError(f"{path}:{line}: frame {row[0]} out of order (expected {expected})")
        present = row[6].strip()
        if present not in ("0", "1"):
            raise DataError(f"{path}:{line}: present must be 0 or 1, got {row[6]!r}")
        if present == "0":
            return None
        x, y, w, h = (float(v) for v in row[2:6])
    except ValueError as exc:
        raise DataError(f"{path}:{line}: {exc}") from exc
    if w <= 0 or h <= 0:
        raise DataError(f"{path}:{line}: box of a present target must have positive size")
    return (x - 1.0, y - 1.0, w, h)


def read_mot_gt(path: Path) -> list[MotBox]:
    """Every row of a MOTChallenge gt.txt in file order; DataError naming file and line for a bad row."""
    rows: list[MotBox] = []
    with _open(path) as handle:
        for line, row in enumerate(csv.reader(handle), start=1):
            if not row:
                continue
            try:
                frame, identity = int(row[0]), int(row[1])
                x, y, w, h = (float(v) for v in row[2:6])
                considered = int(row[6]) != 0 if len(row) > 6 else True
                label = int(row[7]) if len(row) > 7 else MOT_PEDESTRIAN
                visibility = float(row[8]) if len(row) > 8 else 1.0
            except (ValueError, IndexError) as exc:
                raise DataError(f"{path}:{line}: {exc}") from exc
            rows.append(MotBox(frame, identity, (x - 1.0, y - 1.0, w, h), considered, label, visibility))
    return rows


def _open(path: Path) -> TextIO:
    try:
        return path.open(newline="")
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from exc
