"""The synchronous per-frame tracking pipeline: ROIs -> detect -> embed only where needed -> associate."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from lookout.errors import ConfigError, VisionError
from lookout.observations import ActorObservation, Box, Detection
from lookout.tracking.config import TrackerConfig
from lookout.tracking.enrollment import Point, select_enrollment
from lookout.tracking.motion import CameraMotion
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Embedder, Frame
from lookout.vision.roi import PassBudget, Passes, plan_rois, square_around
from lookout.vision.template import TemplateLocator


class RoiDetector(Protocol):
    """A detector that adds closer passes over regions of interest to its full-frame pass."""

    def detect(self, frame: Frame, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        """Detections in frame pixels from a full-frame pass (unless disabled) plus one pass per region."""
        ...


@dataclass(frozen=True, slots=True)
class StageTimes:
    """Wall time of each stage of one frame, in milliseconds, and how many detections were embedded."""

    detect_ms: float
    embed_ms: float
    associate_ms: float
    detections: int
    embedded: int


@dataclass(frozen=True, slots=True)
class DetectionPlan:
    """Which detector passes a frame gets: one per region of interest, and the full frame or not."""

    rois: tuple[Box, ...]
    full_frame: bool


def frame_size(frame: Frame) -> tuple[int, int]:
    """(width, height) of a BGR frame; VisionError when it is not H x W x 3."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise VisionError(f"expected an H x W x 3 BGR frame, got shape {frame.shape}")
    return (int(frame.shape[1]), int(frame.shape[0]))


def embedder_kind(embedder: Embedder) -> str:
    """The embedder's `kind` (which appearance gates fit its distances); "histogram" when it has none."""
    return str(getattr(embedder, "kind", "histogram"))


def follow_looks(locator: TemplateLocator, tracker: Tracker, frame: Frame) -> None:
    """After an update: remember the look of each actor matched to a detection; forget untracked ones."""
    for actor in tracker.actors:
        status = tracker.status(actor)
        if status.state == "tracked" and not status.coasting:
            locator.remember(frame, actor, tracker.last_detection(actor))
        elif status.state != "tracked":
            locator.forget(actor)


class TrackingPipeline:
    """Runs detector, embedder and tracker on one frame at a time, in the calling thread.

    Without a `tracker`, one is made with the appearance gates measured for the embedder's kind; a
    template locator is made when the tracker follows looks (template_s) and none is given.
    """

    def __init__(
        self,
        detector: RoiDetector,
        embedder: Embedder,
        tracker: Tracker | None = None,
        use_rois: bool = True,
        full_frame_every: int = 1,
        locator: TemplateLocator | None = None,
        budget: PassBudget | None = None,
    ) -> None:
        if full_frame_every < 1:
            raise ConfigError(f"full_frame_every must be at least 1, got {full_frame_every}")
        self.detector = detector
        self.embedder = embedder
        self.tracker = tracker or Tracker(TrackerConfig.for_embedder(embedder_kind(embedder)))
        self.use_rois = use_rois
        if locator is None and self.tracker.config.template_s:
            locator = TemplateLocator()
        self.locator = locator
        """Finds a tracked actor by its look when the detector misses it (the tracker's template_s)."""
        self.motion = CameraMotion() if self.tracker.config.camera_motion else None
        """Estimates the camera's motion between frames (the tracker's camera_motion)."""
        self.full_frame_every = full_frame_every
        """With k > 1 the full-frame pass runs on every k-th frame only (ROI passes on every frame)."""
        self.budget = budget
        """When set, the full-frame pass and lost actors' wide regions run as the detector's pixel
        budget allows (`_within_budget`)."""
        self.last_times = StageTimes(0.0, 0.0, 0.0, 0, 0)
        self.last_plan = DetectionPlan((), True)
        """The detector passes `plan` chose last."""
        self._frames = 0

    def enroll(
        self,
        frame: Frame,
        actor: str,
        *,
        box: Box | None = None,
        point: Point | None = None,
        kind: str = "person",
        t: float | None = None,
    ) -> Box:
        """Enroll `actor` from one frame taken at time `t` (seconds; default the latest update's): the
        detection best fitting `box` (else `box` itself) or the smallest one holding `point`; returns the
        enrolled box."""
        size = frame_size(frame)
        if box is None and point is not None:
            h = size[1] / 6.0  # a point's region: half the frame height on a side
            near: Box | None = (point[0] - h / 4.0, point[1] - h / 2.0, h / 2.0, h)
        else:
            near = box
        scale = self.tracker.config.roi_scale
        rois = [square_around(near, size, scale)] if near is not None and self.use_rois else []
        detections = [d for d in self.detector.detect(frame, rois) if d.label == kind]
        chosen = select_enrollment(detections, box=box, point=point)
        enrolled = detections[chosen].box if chosen is not None else box
        assert enrolled is not None
        self.tracker.enroll(actor, enrolled, self.embedder.embed(frame, [enrolled]), kind, t=t)
        if self.locator is not None:
            self.locator.remember(frame, actor, enrolled)
        return enrolled

    def plan(self, size: tuple[int, int]) -> DetectionPlan:
        """The next frame's detector passes, from the tracker's state now (counts one frame)."""
        self._frames += 1
        if not self.use_rois:
            self.last_plan = DetectionPlan((), True)
            return self.last_plan
        # Every actor, lost ones included, has a region (its last box, widened while lost), so the
        # full-frame pass between the k-th frames only finds people far from where anyone was.
        rois = self.tracker.regions_of_interest(size)
        full = not rois or (self._frames - 1) % self.full_frame_every == 0
        if full and self.budget is not None:
            full, rois = self._within_budget(self.budget, size, rois)
        self.last_plan = DetectionPlan(tuple(rois), full)
        return self.last_plan

    def _within_budget(
        self, budget: PassBudget, size: tuple[int, int], rois: list[Box]
    ) -> tuple[bool, list[Box]]:
        """(full-frame pass?, regions) by the budget, most wanted first: every pass; the full-frame pass
        without the regions it shows about as closely (lost actors' wide ones); the regions alone."""
        if not rois:
            budget.choose(size, [Passes(True, 0)])
            return True, rois
        scale = self.tracker.config.roi_scale
        side = budget.closest_side(size)
        boxes = self.tracker.predicted_boxes().values()
        near = [b for b in boxes if square_around(b, size, scale)[2] < side]
        fine = plan_rois(near, size, scale, max_side=side)
        options = [Passes(True, len(rois)), Passes(True, len(fine)), Passes(False, len(rois))]
        chosen = budget.choose(size, options)
        return options[chosen].full_frame, fine if chosen == 1 else rois

    def detect(self, frame: Frame, plan: DetectionPlan) -> list[Detection]:
        """The detection stage alone (the async adapter runs it apart from association)."""
        if not plan.rois:
            return self.detector.detect(frame)
        return self.detector.detect(frame, plan.rois, full_frame=plan.full_frame)

    def associate(
        self, frame: Frame, detections: Sequence[Detection], t: float
    ) -> dict[str, ActorObservation]:
        """Embed the detections the tracker asks for and associate those of the frame taken at time `t`
        (seconds); updates `last_times` but detect_ms."""
        embed_s = 0.0
        size = frame_size(frame)

        def embed(indices: Sequence[int]) -> npt.NDArray[np.float32]:
            nonlocal embed_s
            start = time.perf_counter()
            rows = self.embedder.embed(frame, [detections[j].box for j in indices])
            embed_s += time.perf_counter() - start
            return rows

        locator = self.locator
        locate = locator.finder(frame) if locator is not None else None
        start = time.perf_counter()
        motion = self.motion.update(frame, [d.box for d in detections]) if self.motion is not None else None
        out = self.tracker.update(detections, embed, size, locate, t=t, motion=motion)
        if locator is not None:
            follow_looks(locator, self.tracker, frame)
        total_s = time.perf_counter() - start
        self.last_times = StageTimes(
            self.last_times.detect_ms,
            embed_s * 1e3,
            (total_s - embed_s) * 1e3,
            len(detections),
            self.tracker.embedded_last_update,
        )
        return out

    def step(self, frame: Frame, t: float) -> dict[str, ActorObservation]:
        """Track the frame taken at time `t` (seconds): detect (full frame plus each actor's region), embed
        where needed, associate."""
        size = frame_size(frame)
        start = time.perf_counter()
        detections = self.detect(frame, self.plan(size))
        detect_ms = (time.perf_counter() - start) * 1e3
        out = self.associate(frame, detections, t)
        last = self.last_times
        self.last_times = StageTimes(
            detect_ms, last.embed_ms, last.associate_ms, last.detections, last.embedded
        )
        return out
