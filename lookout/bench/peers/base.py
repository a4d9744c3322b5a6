"""The interface every benchmarked tracker implements, and helpers shared by the adapters."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from lookout.bench.metrics import iou
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

Embeddings = npt.NDArray[np.float32]
"""One unit row per detection, in the order of the detection list (shape n x dim)."""


class Answer(NamedTuple):
    """A tracker's box for the enrolled actor in one frame and its confidence in [0, 1]."""

    box: Box
    confidence: float = 1.0


class PeerTracker(Protocol):
    """One tracker following one enrolled actor over a sequence.

    `uses_detections` trackers are started from the detection that best fits the first ground-truth
    box, the others from the box itself; `uses_embeddings` says whether T includes embedding time;
    only `uses_frames` trackers look at the pixels (the others get a blank frame of the right size).
    """

    name: str
    uses_detections: bool
    uses_embeddings: bool
    uses_frames: bool

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Enroll the actor at `first_box` in the first frame, taken at time `t` (seconds; not scored)."""
        ...

    def step(
        self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> Answer | None:
        """The actor's box in the next frame, taken at time `t`, or None when the tracker gives none."""
        ...


def best_fit(detections: Sequence[Detection], box: Box) -> int | None:
    """Index of the detection overlapping `box` most, or None when none overlaps it."""
    best, best_iou = None, 0.0
    for i, det in enumerate(detections):
        overlap = iou(det.box, box)
        if overlap > best_iou:
            best, best_iou = i, overlap
    return best


def xyxy(detections: Sequence[Detection]) -> npt.NDArray[np.float64]:
    """Detection boxes as an n x 4 array of (x0, y0, x1, y1)."""
    if not detections:
        return np.zeros((0, 4), dtype=np.float64)
    return np.array([(x, y, x + w, y + h) for (x, y, w, h) in (d.box for d in detections)], dtype=np.float64)


def box_from_xyxy(row: Sequence[float] | npt.NDArray[np.float64]) -> Box:
    """An (x, y, w, h) box from (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = (float(v) for v in row[:4])
    return (x0, y0, x1 - x0, y1 - y0)
