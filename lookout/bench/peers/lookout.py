"""The LookOut tracker and its Table 2 ablations behind the benchmark interface."""

from __future__ import annotations

from collections.abc import Sequence

from lookout.bench.peers.base import Answer, Embeddings, best_fit
from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.tracking.config import ABLATIONS, TrackerConfig
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Frame

ACTOR = "actor"


def tracker_name(ablation: str) -> str:
    """The benchmark name of an ablation: "lookout" for the full tracker, else "lookout-<ablation>"."""
    return "lookout" if ablation == "full" else "lookout-" + ablation.replace("_", "-")


NAMES = {tracker_name(a): a for a in ABLATIONS}
"""Benchmark name -> TrackerConfig ablation."""


class LookOutTracker:
    """LookOut's tracker following one enrolled actor; it answers only while the actor is tracked."""

    uses_detections = True
    uses_embeddings = True
    uses_frames = False

    def __init__(self, ablation: str = "full", seed: int = 0, config: TrackerConfig | None = None) -> None:
        self.name = tracker_name(ablation)
        self.config = config or TrackerConfig.ablated(ablation, seed=seed)
        self._tracker = Tracker(self.config)

    def start(
        self, frame: Frame, first_box: Box, detections: Sequence[Detection], embeddings: Embeddings
    ) -> None:
        """Enroll the actor from the detection best fitting `first_box`, with its one encoding."""
        index = best_fit(detections, first_box)
        if index is None:
            raise DataError(f"no detection overlaps the enrollment box {first_box}")
        self._tracker.enroll(ACTOR, detections[index].box, embeddings[index : index + 1])

    def step(self, frame: Frame, detections: Sequence[Detection], embeddings: Embeddings) -> Answer | None:
        """The tracker's smoothed box while the actor is tracked; None while lost or recovering."""
        size = (int(frame.shape[1]), int(frame.shape[0]))
        observation = self._tracker.update(detections, embeddings, size)[ACTOR]
        return Answer(observation.box) if observation.visible and observation.box is not None else None

    @property
    def embedded_last_update(self) -> int:
        """How many detections the last step embedded (LookOut embeds only those it compares)."""
        return self._tracker.embedded_last_update

    @property
    def tracker(self) -> Tracker:
        """The wrapped LookOut tracker."""
        return self._tracker
