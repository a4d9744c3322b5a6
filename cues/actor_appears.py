"""Actor appears: fires once the actor has been tracked for `after_s` without a break."""

from __future__ import annotations

from typing import Literal

from cues.base import ConditionCue
from lookout.observations import FrameObservation
from lookout.script.fields import ActorRef


class ActorAppearsCue(ConditionCue):
    """Fires when `actor` is visible (tracked with a box) continuously for `after_s`.

    An actor never enrolled or never seen is never visible, so this cue then never fires.
    """

    type: Literal["actor_appears"] = "actor_appears"
    actor: ActorRef

    def actors(self) -> tuple[str, ...]:
        """The watched actor."""
        return (self.actor,)

    def holds(self, observation: FrameObservation) -> bool:
        """The actor is visible."""
        return observation.actor(self.actor).visible

    def describe(self) -> str:
        """'A appeared'."""
        return f"{self.actor} appeared"


CUE = ActorAppearsCue
