"""Actor size: fires when the actor's box height, as a fraction of the frame, passes a bound."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from cues.base import ConditionCue
from lookout.observations import FrameObservation, height_fraction
from lookout.script.fields import ActorRef


class ActorSizeCue(ConditionCue):
    """Fires when `actor` is visible with box height >= `min_height` and/or <= `max_height` for `after_s`."""

    type: Literal["actor_size"] = "actor_size"
    actor: ActorRef
    min_height: float | None = Field(None, gt=0.0, le=1.0, description="Fire once at least this tall")
    max_height: float | None = Field(None, gt=0.0, le=1.0, description="Fire once at most this tall")

    @model_validator(mode="after")
    def _bounded(self) -> Self:
        if self.min_height is None and self.max_height is None:
            raise ValueError("actor_size needs min_height, max_height or both")
        if self.min_height is not None and self.max_height is not None and self.min_height > self.max_height:
            raise ValueError(f"min_height {self.min_height:g} is above max_height {self.max_height:g}")
        return self

    def actors(self) -> tuple[str, ...]:
        """The watched actor."""
        return (self.actor,)

    def holds(self, observation: FrameObservation) -> bool:
        """The actor's height fraction is within the bounds."""
        box = observation.actor(self.actor).visible_box
        if box is None:
            return False
        height = height_fraction(box, observation.frame_size)
        above = self.min_height is None or height >= self.min_height
        below = self.max_height is None or height <= self.max_height
        return above and below

    def describe(self) -> str:
        """'A is large' or 'A is small'."""
        return f"{self.actor} is {'large' if self.min_height is not None else 'small'} enough"


CUE = ActorSizeCue
