"""Data that flows through a frame: detections, per-actor observations and the tracked point."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

Box = tuple[float, float, float, float]
"""A box as (x, y, w, h): top-left corner plus size, in frame pixels."""

TRACKED_POINT_BELOW_TOP = 0.20
"""The tracked point sits this fraction of the box height below the box top (paper, Impl. Details)."""

TrackState = Literal["tracked", "recovering", "lost"]
Standing = Literal["tracked", "uncertain", "lost"]
"""How sure the tracker is of an actor, for control and the operator (ActorObservation.standing)."""


@dataclass(frozen=True, slots=True)
class Detection:
    """One detector output: a box in frame pixels, its score and its class label."""

    box: Box
    score: float
    label: str = "person"


@dataclass(frozen=True, slots=True)
class ActorObservation:
    """What the tracker says of one enrolled actor in one frame; `box` is None unless visible."""

    actor: str
    box: Box | None
    state: TrackState = "tracked"
    measured: bool = True
    """False when no detection was matched this update and `box` is the tracker's estimate: its Kalman
    prediction (coasting) or where the template locator found the actor's look."""
    uncertain: bool = False
    """True when the tracker doubts that the box is the actor's (its identity margin is below
    TrackerConfig.min_identity_margin): the tracker follows it, control and cues do not."""

    @property
    def visible(self) -> bool:
        """True when the tracker gives a detector-measured box for the actor and is sure of it (tracked,
        not lost, recovering or uncertain, not held on an estimate: control and cues act on what the
        detector saw of the actor)."""
        return self.box is not None and self.state == "tracked" and self.measured and not self.uncertain

    @property
    def standing(self) -> Standing:
        """ "lost"; "uncertain" while recovering or while the box's identity is in doubt; else "tracked"
        (also while briefly held on an estimate through missed detections)."""
        if self.state == "lost":
            return "lost"
        return "uncertain" if self.state == "recovering" or self.uncertain else "tracked"

    @property
    def estimated_box(self) -> Box | None:
        """The tracker's box while the actor is tracked, measured or predicted, else None."""
        return self.box if self.state == "tracked" else None

    @property
    def visible_box(self) -> Box | None:
        """The box while the actor is visible, else None."""
        return self.box if self.visible else None


@dataclass(frozen=True, slots=True)
class FrameObservation:
    """Every enrolled actor's observation at time `t` (seconds) in a frame of `frame_size` (w, h)."""

    t: float
    frame_size: tuple[int, int]
    actors: Mapping[str, ActorObservation] = field(default_factory=dict)

    def actor(self, actor_id: str) -> ActorObservation:
        """The observation of `actor_id`; an actor the tracker does not know is lost."""
        return self.actors.get(actor_id, ActorObservation(actor_id, None, "lost"))


def tracked_point(box: Box, frame_size: tuple[int, int]) -> tuple[float, float]:
    """The actor's tracked point in screen fractions: box centre x, 20 % of its height below the top."""
    x, y, w, h = box
    fw, fh = frame_size
    return ((x + w / 2.0) / fw, (y + TRACKED_POINT_BELOW_TOP * h) / fh)


def height_fraction(box: Box, frame_size: tuple[int, int]) -> float:
    """Box height as a fraction of the frame height."""
    return box[3] / frame_size[1]


def clip_box(box: Box, frame_size: tuple[int, int]) -> Box:
    """`box` cut to the frame, at least 1 x 1 pixel."""
    x, y, w, h = box
    fw, fh = frame_size
    x0, y0 = max(0.0, x), max(0.0, y)
    x1, y1 = min(float(fw), x + w), min(float(fh), y + h)
    return (x0, y0, max(x1 - x0, 1.0), max(y1 - y0, 1.0))
