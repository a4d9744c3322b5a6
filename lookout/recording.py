"""Outputs that survive a crash: JSON lines flushed per record, JSON files replaced atomically, and an
MJPEG stream flushed per frame (no index, so a killed writer leaves a playable file)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Self

import numpy as np
import numpy.typing as npt

from lookout.errors import DataError


def jsonable(value: Any) -> Any:
    """`value` as plain JSON data: dataclasses and pydantic models as objects, tuples as lists, numpy
    scalars as numbers, non-finite floats as None."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    dump = getattr(value, "model_dump", None)
    if callable(dump):
        return jsonable(dump(mode="json"))
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


class _FlushedFile:
    """A file written record by record; closing is idempotent, and it works as a context manager."""

    _handle: IO[Any] | None

    def close(self) -> None:
        """Close the file; idempotent."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class JsonlWriter(_FlushedFile):
    """Appends one JSON object per line and flushes it, so a crash keeps every line written before it."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.lines = 0
        self._handle: IO[str] | None = path.open("w", encoding="utf-8")

    def write(self, record: Mapping[str, Any]) -> None:
        """Append `record` (made JSON-safe with `jsonable`) as one line, flushed to the OS."""
        if self._handle is None:
            raise DataError(f"{self.path}: written after close")
        self._handle.write(json.dumps(jsonable(record), allow_nan=False) + "\n")
        self._handle.flush()
        self.lines += 1


def read_jsonl(path: Path) -> Iterator[dict[str, Any]]:
    """Each line's object; a torn last line (the writer was killed mid-line) is skipped, any other bad
    line is a DataError naming the file and line."""
    with path.open(encoding="utf-8") as handle:
        lines = handle.read().split("\n")
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            if number == len(lines):  # no newline after it: cut off by a crash
                return
            raise DataError(f"{path}:{number}: not a JSON line: {exc}") from exc
        if not isinstance(record, dict):
            raise DataError(f"{path}:{number}: expected a JSON object")
        yield record


def write_json_atomic(path: Path, document: Any) -> Path:
    """Write `document` as indented JSON to a temporary file beside `path`, then rename it over `path`:
    readers see the old file or the new one, never half of one."""
    text = json.dumps(jsonable(document), indent=2, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o644)  # readable like the other outputs, not mkstemp's 0600
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class MjpegWriter(_FlushedFile):
    """A raw MJPEG stream (one JPEG after another, flushed per frame): no header or index to finish, so
    the file plays (ffplay, mpv, VLC, cv2.VideoCapture) up to the last frame even after a kill -9.
    The stream stores no frame rate: players assume 25 fps unless told (`ffplay -framerate 30 FILE`)."""

    def __init__(self, path: Path, quality: int = 85) -> None:
        self.path = path
        self.frames = 0
        self._quality = quality
        self._handle: IO[bytes] | None = path.open("wb")

    def write(self, image: np.ndarray[Any, Any]) -> None:
        """Append one BGR frame."""
        import cv2

        if self._handle is None:
            raise DataError(f"{self.path}: written after close")
        ok, buffer = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self._quality])
        if not ok:
            raise DataError(f"{self.path}: cannot encode a {image.shape} frame as JPEG")
        self._handle.write(buffer.tobytes())
        self._handle.flush()
        self.frames += 1


def read_mjpeg(path: Path) -> Iterator[npt.NDArray[np.uint8]]:
    """The frames of an MJPEG stream written by MjpegWriter, in order, decoded by OpenCV's FFmpeg."""
    import cv2

    capture = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    if not capture.isOpened():
        raise DataError(f"{path}: cannot open the MJPEG stream")
    try:
        while True:
            ok, image = capture.read()
            if not ok:
                return
            yield np.asarray(image, dtype=np.uint8)
    finally:
        capture.release()
