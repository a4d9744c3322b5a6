"""The synchronous per-frame tracking pipeline: ROIs -> detect -> embed only where needed -> associate."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from lookout.errors import VisionError
from lookout.observations import ActorObservation, Box, Detection
from lookout.tracking.tracker import Point, Tracker, select_enrollment
from lookout.vision.base import Embedder, Frame


class RoiDetector(Protocol):
    """A detector that adds closer passes over regions of interest to its full-frame pass."""

    def detect(self, frame: Frame, rois: Sequence[Box] = ()) -> list[Detection]:
        """Detections in frame pixels from a full-frame pass plus one pass per region."""
        ...


@dataclass(frozen=True, slots=True)
class StageTimes:
    """Wall time of each stage of one frame, in milliseconds, and how many detections were embedded."""

    detect_ms: float
    embed_ms: float
    associate_ms: float
    detections: int
    embedded: int


def frame_size(frame: Frame) -> tuple[int, int]:
    """(width, height) of a BGR frame; VisionError when it is not H x W x 3."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise VisionError(f"expected an H x W x 3 BGR frame, got shape {frame.shape}")
    return (int(frame.shape[1]), int(frame.shape[0]))


class TrackingPipeline:
    """Runs detector, embedder and tracker on one frame at a time, in the calling thread."""

    def __init__(
        self, detector: RoiDetector, embedder: Embedder, tracker: Tracker | None = None, use_rois: bool = True
    ) -> None:
        self.detector = detector
        self.embedder = embedder
        self.tracker = tracker or Tracker()
        self.use_rois = use_rois
        self.last_times = StageTimes(0.0, 0.0, 0.0, 0, 0)

    def enroll(
        self,
        frame: Frame,
        actor: str,
        *,
        box: Box | None = None,
        point: Point | None = None,
        kind: str = "person",
    ) -> Box:
        """Enroll `actor` from one frame: the detection best fitting `box` or holding `point`."""
        rois = [box] if box is not None and self.use_rois else []
        detections = [d for d in self.detector.detect(frame, rois) if d.label == kind]
        chosen = detections[select_enrollment(detections, box=box, point=point)]
        encoding = self.embedder.embed(frame, [chosen.box])
        self.tracker.enroll(actor, chosen.box, encoding, kind)
        return chosen.box

    def detect(self, frame: Frame, rois: Sequence[Box]) -> list[Detection]:
        """The detection stage alone (used by the async adapter to pipeline the stages)."""
        return self.detector.detect(frame, rois if self.use_rois else ())

    def associate(self, frame: Frame, detections: Sequence[Detection]) -> dict[str, ActorObservation]:
        """Embed the detections the tracker asks for and associate; updates `last_times` but detect_ms."""
        embed_s = 0.0
        size = frame_size(frame)

        def embed(indices: Sequence[int]) -> npt.NDArray[np.float32]:
            nonlocal embed_s
            start = time.perf_counter()
            rows = self.embedder.embed(frame, [detections[j].box for j in indices])
            embed_s += time.perf_counter() - start
            return rows

        start = time.perf_counter()
        out = self.tracker.update(detections, embed, size)
        total_s = time.perf_counter() - start
        self.last_times = StageTimes(
            self.last_times.detect_ms,
            embed_s * 1e3,
            (total_s - embed_s) * 1e3,
            len(detections),
            self.tracker.embedded_last_update,
        )
        return out

    def step(self, frame: Frame) -> dict[str, ActorObservation]:
        """Track one frame: detect (full frame plus each actor's region), embed where needed, associate."""
        size = frame_size(frame)
        start = time.perf_counter()
        detections = self.detect(frame, self.tracker.regions_of_interest(size))
        detect_ms = (time.perf_counter() - start) * 1e3
        out = self.associate(frame, detections)
        t = self.last_times
        self.last_times = StageTimes(detect_ms, t.embed_ms, t.associate_ms, t.detections, t.embedded)
        return out
