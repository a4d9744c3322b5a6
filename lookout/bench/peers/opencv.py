"""OpenCV single-object trackers: MIL (base package); KCF, CSRT, TLD, MedianFlow (contrib, optional)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import cv2

from lookout.bench.peers.base import Answer, Embeddings
from lookout.errors import PeerUnavailableError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

_FACTORIES: dict[str, tuple[str, ...]] = {
    "mil": ("TrackerMIL_create", "legacy.TrackerMIL_create"),
    "kcf": ("TrackerKCF_create", "legacy.TrackerKCF_create"),
    "csrt": ("TrackerCSRT_create", "legacy.TrackerCSRT_create"),
    "tld": ("legacy.TrackerTLD_create", "TrackerTLD_create"),
    "medianflow": ("legacy.TrackerMedianFlow_create", "TrackerMedianFlow_create"),
}
NAMES = tuple(_FACTORIES)


def _factory(kind: str) -> Callable[[], Any]:
    for dotted in _FACTORIES[kind]:
        owner: Any = cv2
        for part in dotted.split("."):
            owner = getattr(owner, part, None)
            if owner is None:
                break
        if owner is not None:
            return owner  # type: ignore[no-any-return]
    raise PeerUnavailableError(
        f"OpenCV {cv2.__version__} has no {kind.upper()} tracker "
        "(it needs opencv-contrib-python-headless; see docs/benchmarks.md)"
    )


class OpenCvTracker:
    """An OpenCV tracker started from the first ground-truth box; answers nothing once it fails."""

    uses_detections = False
    uses_embeddings = False
    uses_frames = True

    def __init__(self, kind: str) -> None:
        if kind not in _FACTORIES:
            raise PeerUnavailableError(f"unknown OpenCV tracker {kind!r}; known: {', '.join(NAMES)}")
        self.name = f"opencv-{kind}"
        self._create = _factory(kind)
        self._tracker: Any = None

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Initialise on `first_box`, rounded to whole pixels inside the frame."""
        h, w = frame.shape[:2]
        x0 = max(0, round(first_box[0]))
        y0 = max(0, round(first_box[1]))
        x1 = min(w, round(first_box[0] + first_box[2]))
        y1 = min(h, round(first_box[1] + first_box[3]))
        self._tracker = self._create()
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
