"""norfair (BSD-3) with IoU matching and its re-identification phase on LookOut's encodings.

The actor's object is the one created from the detection that best fits the first ground-truth box;
the adapter answers with norfair's estimate while norfair reports that object as active, and follows
it when norfair's re-identification merges it into an older object.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from lookout.bench.peers.base import Answer, Embeddings, best_fit, box_from_xyxy, xyxy
from lookout.errors import PeerUnavailableError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

IOU_DISTANCE_THRESHOLD = 0.7
"""Match when 1 - IoU is below this, i.e. IoU above 0.3 (SORT's gate)."""
REID_DISTANCE_THRESHOLD = 0.3
"""Cosine distance under which a dead object is re-identified with a new one."""
REID_HIT_COUNTER_MAX = 500
"""Frames a dead object stays available for re-identification (norfair's ReID demo value)."""


def _reid_distance(obj: Any, candidate: Any) -> float:
    a = obj.last_detection.embedding
    b = candidate.last_detection.embedding
    return float(1.0 - np.dot(a, b))


class NorfairTracker:
    """norfair's Tracker following the enrolled actor's object."""

    name = "norfair"
    uses_detections = True
    uses_embeddings = True
    uses_frames = False

    def __init__(self) -> None:
        try:
            self._norfair = importlib.import_module("norfair")
        except ImportError as exc:
            raise PeerUnavailableError(f"norfair is not importable ({exc})") from exc
        self._tracker: Any = None
        self._object: Any = None

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Feed the first frame and hold the object created from the detection at `first_box`."""
        self._tracker = self._norfair.Tracker(
            distance_function="iou",
            distance_threshold=IOU_DISTANCE_THRESHOLD,
            reid_distance_function=_reid_distance,
            reid_distance_threshold=REID_DISTANCE_THRESHOLD,
            reid_hit_counter_max=REID_HIT_COUNTER_MAX,
        )
        converted = self._convert(detections, embeddings)
        self._tracker.update(converted)
        index = best_fit(detections, first_box)
        self._object = None
        if index is not None:
            target = converted[index]
            self._object = next(
                (o for o in self._tracker.tracked_objects if o.last_detection is target), None
            )

    def step(
        self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> Answer | None:
        """norfair's estimate of the held object while norfair reports it active."""
        active = self._tracker.update(self._convert(detections, embeddings))
        obj = self._follow(self._object)
        self._object = obj
        if obj is None:
            return None
        if not any(o is obj for o in active):
            return None
        box = box_from_xyxy(np.asarray(obj.estimate, dtype=np.float64).reshape(-1))
        if box[2] <= 0 or box[3] <= 0:
            return None
        scores = obj.last_detection.scores
        return Answer(box, 1.0 if scores is None else float(np.mean(scores)))

    def _follow(self, obj: Any) -> Any:
        """The held object, or the one norfair's re-identification merged it into; None once dropped."""
        if obj is None or any(o is obj for o in self._tracker.tracked_objects):
            return obj
        return next(
            (o for o in self._tracker.tracked_objects if o.last_detection is obj.last_detection), None
        )

    def _convert(self, detections: Sequence[Detection], embeddings: Embeddings) -> list[Any]:
        boxes = xyxy(detections)
        return [
            self._norfair.Detection(
                points=boxes[i].reshape(2, 2),
                scores=np.array([d.score, d.score]),
                embedding=embeddings[i],
            )
            for i, d in enumerate(detections)
        ]
