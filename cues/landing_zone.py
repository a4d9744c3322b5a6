"""Landing zone: fires when the actor's tracked point is inside a screen rectangle."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from cues.base import ConditionCue
from lookout.observations import FrameObservation, tracked_point
from lookout.script.fields import ActorRef, Zone


class LandingZoneCue(ConditionCue):
    """Fires when `actor` is visible with its tracked point in `zone` (edges included) for `after_s`."""

    type: Literal["landing_zone"] = "landing_zone"
    actor: ActorRef
    zone: Zone = Field(description="[x0, y0, x1, y1] in screen fractions")

    def actors(self) -> tuple[str, ...]:
        """The watched actor."""
        return (self.actor,)

    def holds(self, observation: FrameObservation) -> bool:
        """The actor's tracked point is inside the zone."""
        box = observation.actor(self.actor).visible_box
        if box is None:
            return False
        x, y = tracked_point(box, observation.frame_size)
        x0, y0, x1, y1 = self.zone
        return x0 <= x <= x1 and y0 <= y <= y1

    def describe(self) -> str:
        """'A in the landing zone'."""
        return f"{self.actor} in the landing zone"


CUE = LandingZoneCue
