"""Actor disappears: fires once the actor has been out of sight for `after_s` without a break."""

from __future__ import annotations

from typing import Literal

from cues.base import ConditionCue
from lookout.observations import FrameObservation
from lookout.script.fields import ActorRef


class ActorDisappearsCue(ConditionCue):
    """Fires when `actor` is not visible (lost, recovering, or not enrolled) continuously for `after_s`.

    An actor never enrolled counts as out of sight, so this cue fires `after_s` after the step's first
    frame.
    """

    type: Literal["actor_disappears"] = "actor_disappears"
    actor: ActorRef

    def actors(self) -> tuple[str, ...]:
        """The watched actor."""
        return (self.actor,)

    def holds(self, observation: FrameObservation) -> bool:
        """The actor is not visible."""
        return not observation.actor(self.actor).visible

    def describe(self) -> str:
        """'A disappeared'."""
        return f"{self.actor} disappeared"


CUE = ActorDisappearsCue
