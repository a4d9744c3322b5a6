"""The LookOut tracker and its Table 2 ablations behind the benchmark interface."""

from __future__ import annotations

from collections.abc import Sequence

from lookout.bench.peers.base import Answer, Embeddings, best_fit
from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.settings import VisionSettings
from lookout.tracking.config import VARIANTS, TrackerConfig, appearance_gates
from lookout.tracking.motion import CameraMotion
from lookout.tracking.pipeline import follow_looks
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Frame
from lookout.vision.template import TemplateLocator

ACTOR = "actor"
DEFAULT_EMBEDDER: str = VisionSettings.model_fields["embedder"].default
"""The embedder kind whose gates LookOut's variants use unless told otherwise: the settings' default."""


def tracker_name(variant: str) -> str:
    """The benchmark name of a variant: "lookout" for the full tracker, else "lookout-<variant>"."""
    return "lookout" if variant == "full" else "lookout-" + variant.replace("_", "-")


NAMES = {tracker_name(v): v for v in VARIANTS}
"""Benchmark name -> TrackerConfig variant."""


class LookOutTracker:
    """LookOut's tracker following one enrolled actor; it answers only while the actor is tracked.

    Variants that follow looks where the detector misses (template_s) see the frames."""

    uses_detections = True
    uses_embeddings = True

    def __init__(
        self,
        variant: str = "full",
        seed: int = 0,
        embedder: str = DEFAULT_EMBEDDER,
        config: TrackerConfig | None = None,
    ) -> None:
        self.name = tracker_name(variant)
        self.config = config or TrackerConfig.ablated(variant, seed=seed, **appearance_gates(embedder))
        self._tracker = Tracker(self.config)
        self._locator = TemplateLocator() if self.config.template_s else None
        self._motion = CameraMotion() if self.config.camera_motion else None
        self.uses_frames = self._locator is not None or self._motion is not None

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> None:
        """Enroll the actor from the detection best fitting `first_box`, with its one encoding."""
        index = best_fit(detections, first_box)
        if index is None:
            raise DataError(f"no detection overlaps the enrollment box {first_box}")
        self._tracker.enroll(ACTOR, detections[index].box, embeddings[index : index + 1], t=t)
        if self._locator is not None:
            self._locator.remember(frame, ACTOR, detections[index].box)
        if self._motion is not None:
            self._motion.update(frame, [d.box for d in detections])

    def step(
        self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings, t: float
    ) -> Answer | None:
        """The tracker's smoothed box while the actor is tracked; None while lost or recovering."""
        size = (int(frame.shape[1]), int(frame.shape[0]))
        locator = self._locator
        locate = locator.finder(frame) if locator is not None else None
        motion = self._motion.update(frame, [d.box for d in detections]) if self._motion is not None else None
        observation = self._tracker.update(detections, embeddings, size, locate, t=t, motion=motion)[ACTOR]
        if locator is not None:
            follow_looks(locator, self._tracker, frame)
        return Answer(observation.box) if observation.visible and observation.box is not None else None

    @property
    def embedded_last_update(self) -> int:
        """How many detections the last step embedded (LookOut embeds only those it compares)."""
        return self._tracker.embedded_last_update

    @property
    def tracker(self) -> Tracker:
        """The wrapped LookOut tracker."""
        return self._tracker
