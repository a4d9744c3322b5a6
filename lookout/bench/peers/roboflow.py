"""SORT, ByteTrack, OC-SORT and BoT-SORT (motion only) from the Apache-2.0 `trackers` package.

The actor's track is the one spawned from the detection that best fits the first ground-truth box;
the adapter holds that tracklet and answers with its box on frames where the library reports it
under a confirmed id. Once the library drops the tracklet it answers nothing, as in the paper.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from lookout.bench.metrics import iou
from lookout.bench.peers.base import Answer, Embeddings, best_fit, box_from_xyxy, xyxy
from lookout.errors import PeerUnavailableError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

_CLASSES = {
    "sort": "SORTTracker",
    "bytetrack": "ByteTrackTracker",
    "ocsort": "OCSORTTracker",
    "botsort": "BoTSORTTracker",
}
NAMES = tuple(_CLASSES)


def _modules() -> tuple[Any, Any]:
    try:
        return importlib.import_module("trackers"), importlib.import_module("supervision")
    except ImportError as exc:
        raise PeerUnavailableError(
            f"the `trackers` package is not importable ({exc}); see scripts/bootstrap"
        ) from exc


class RoboflowTracker:
    """One multi-object tracker of the `trackers` package following the enrolled actor's track."""

    uses_detections = True
    uses_embeddings = False
    uses_frames: bool

    def __init__(self, kind: str) -> None:
        if kind not in _CLASSES:
            raise PeerUnavailableError(f"unknown tracker {kind!r}; known: {', '.join(NAMES)}")
        self._trackers, self._sv = _modules()
        self.name = kind
        self.uses_frames = kind == "botsort"
        self._kind = kind
        self._tracker: Any = None
        self._track: Any = None

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Feed the first frame and hold the tracklet spawned from the detection at `first_box`."""
        self._tracker = getattr(self._trackers, _CLASSES[self._kind])()
        self._update(frame, detections)
        index = best_fit(detections, first_box)
        self._track = None
        if index is not None:
            target = detections[index].box
            candidates = [(iou(box_from_xyxy(t.get_state_bbox()), target), t) for t in self._tracker.tracks]
            overlap, track = max(candidates, key=lambda c: c[0], default=(0.0, None))
            self._track = track if overlap > 0 else None

    def step(
        self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> Answer | None:
        """The held track's box when the library reports it this frame under its id."""
        result = self._update(frame, detections)
        track = self._track
        if track is None or not any(t is track for t in self._tracker.tracks):
            self._track = None
            return None
        if track.tracker_id < 0:
            return None
        hits = np.flatnonzero(np.asarray(result.tracker_id) == track.tracker_id)
        if len(hits) == 0:
            return None
        i = int(hits[0])
        score = 1.0 if result.confidence is None else float(result.confidence[i])
        return Answer(box_from_xyxy(result.xyxy[i]), score)

    def _update(self, frame: Frame, detections: Sequence[Detection]) -> Any:
        boxes = xyxy(detections)
        if len(boxes):
            dets = self._sv.Detections(
                xyxy=boxes.astype(np.float32),
                confidence=np.array([d.score for d in detections], dtype=np.float32),
                class_id=np.zeros(len(detections), dtype=int),
            )
        else:
            dets = self._sv.Detections.empty()
        if self._kind == "botsort":
            return self._tracker.update(dets, frame)
        return self._tracker.update(dets)
