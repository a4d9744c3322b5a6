"""OpenCV single-object trackers: MIL (base package); KCF, CSRT, TLD, MedianFlow (contrib build).

The contrib build is a superset of opencv-python-headless and would replace the package's cv2, so
scripts/bootstrap installs it into a folder of its own (CONTRIB_DIR, or LOOKOUT_OPENCV_CONTRIB) and a
tracker the base cv2 lacks runs in a worker process with that folder first on its path
(lookout.bench.opencv_worker).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import cv2

import lookout
from lookout.bench.opencv_worker import FACTORIES, factory
from lookout.bench.peers.base import Answer, Embeddings
from lookout.errors import PeerUnavailableError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

NAMES = tuple(FACTORIES)
CONTRIB_ENV = "LOOKOUT_OPENCV_CONTRIB"
CONTRIB_DIR = Path(lookout.__file__).resolve().parent.parent / ".venv-peers" / "opencv-contrib"
"""Where scripts/bootstrap installs opencv-contrib-python-headless (the repository's .venv-peers)."""

Rect = tuple[int, int, int, int]


def contrib_dir() -> Path | None:
    """The folder holding the contrib build's cv2 (LOOKOUT_OPENCV_CONTRIB, else CONTRIB_DIR), if any."""
    configured = os.environ.get(CONTRIB_ENV)
    folder = Path(configured) if configured else CONTRIB_DIR
    return folder if (folder / "cv2").is_dir() else None


class _Worker:
    """A tracker of `kind` in a worker process whose cv2 is the contrib build in `folder`."""

    def __init__(self, kind: str, folder: Path) -> None:
        path = os.pathsep.join([str(folder), str(Path(lookout.__file__).resolve().parent.parent)])
        env = {**os.environ, "PYTHONPATH": path}
        self._kind = kind
        self._process = subprocess.Popen(
            [sys.executable, "-m", "lookout.bench.opencv_worker", kind],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
        )

    def init(self, frame: Frame, rect: Rect) -> None:
        self._call(("init", frame, rect))

    def update(self, frame: Frame) -> tuple[bool, tuple[float, ...]]:
        found, rect = self._call(("update", frame))
        return bool(found), tuple(rect)

    def close(self) -> None:
        if self._process.poll() is None:
            assert self._process.stdin is not None
            self._process.stdin.close()
            self._process.wait(10.0)

    def _call(self, request: tuple[object, ...]) -> Any:
        requests: IO[bytes] | None = self._process.stdin
        replies: IO[bytes] | None = self._process.stdout
        assert requests is not None
        assert replies is not None
        try:
            pickle.dump(request, requests, protocol=pickle.HIGHEST_PROTOCOL)
            requests.flush()
            status, value = pickle.load(replies)
        except (BrokenPipeError, EOFError) as exc:
            raise PeerUnavailableError(f"the OpenCV {self._kind.upper()} worker process ended") from exc
        if status != "ok":
            raise PeerUnavailableError(f"OpenCV {self._kind.upper()} worker: {value}")
        return value


class OpenCvTracker:
    """An OpenCV tracker started from the first ground-truth box; answers nothing once it fails."""

    uses_detections = False
    uses_embeddings = False
    uses_frames = True

    def __init__(self, kind: str) -> None:
        if kind not in FACTORIES:
            raise PeerUnavailableError(f"unknown OpenCV tracker {kind!r}; known: {', '.join(NAMES)}")
        self.name = f"opencv-{kind}"
        self._kind = kind
        self._create = factory(kind)
        self._contrib = contrib_dir() if self._create is None else None
        if self._create is None and self._contrib is None:
            raise PeerUnavailableError(
                f"OpenCV {cv2.__version__} has no {kind.upper()} tracker and no contrib build was found in"
                f" {CONTRIB_DIR} or ${CONTRIB_ENV} (scripts/bootstrap installs it; see docs/benchmarks.md)"
            )
        self._tracker: Any = None

    @property
    def in_worker(self) -> bool:
        """Whether this tracker runs in a worker process (the base cv2 lacks it)."""
        return self._contrib is not None

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Initialise on `first_box`, rounded to whole pixels inside the frame."""
        h, w = frame.shape[:2]
        x0 = max(0, round(first_box[0]))
        y0 = max(0, round(first_box[1]))
        x1 = min(w, round(first_box[0] + first_box[2]))
        y1 = min(h, round(first_box[1] + first_box[3]))
        self.close()
        if self._create is not None:
            self._tracker = self._create()
        else:
            assert self._contrib is not None
            self._tracker = _Worker(self._kind, self._contrib)
        self._tracker.init(frame, (x0, y0, max(1, x1 - x0), max(1, y1 - y0)))

    def step(
        self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> Answer | None:
        """The tracker's box, or None on a frame where it reports failure."""
        ok, rect = self._tracker.update(frame)
        if not ok:
            return None
        x, y, w, h = (float(v) for v in rect)
        return Answer((x, y, w, h)) if w > 0 and h > 0 else None

    def close(self) -> None:
        """End the worker process, if any."""
        if isinstance(self._tracker, _Worker):
            self._tracker.close()
        self._tracker = None

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter exit the pipes may already be gone
            self.close()
