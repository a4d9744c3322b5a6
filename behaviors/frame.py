"""Frame: keep one or more actors at screen points, each lenient within an ellipse."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from behaviors.base import Behavior
from lookout.control.request import ControlRequest, FramingTarget
from lookout.script.fields import ActorRef, Point, Radii, ScriptPart

DEFAULT_LENIENCY = (0.05, 0.05)
"""Leniency radii when a target gives none: a tight ellipse, near the smallest that stays smooth."""


class FrameTarget(ScriptPart):
    """Frame `actor` with its tracked point at `at`, lenient within radii `leniency`."""

    actor: ActorRef
    at: Point
    leniency: Radii = DEFAULT_LENIENCY

    def framing(self) -> FramingTarget:
        """This target as the controller's FramingTarget."""
        return FramingTarget(self.actor, self.at, self.leniency)


class FrameBehavior(Behavior):
    """Actor-based framing: the controller keeps every target's actor at its required point."""

    type: Literal["frame"] = "frame"
    targets: tuple[FrameTarget, ...] = Field(min_length=1, description="Actors to frame and where")

    @field_validator("targets")
    @classmethod
    def _one_target_per_actor(cls, targets: tuple[FrameTarget, ...]) -> tuple[FrameTarget, ...]:
        seen: set[str] = set()
        for target in targets:
            if target.actor in seen:
                raise ValueError(f"actor '{target.actor}' is a target twice; give each actor one point")
            seen.add(target.actor)
        return targets

    def actors(self) -> tuple[str, ...]:
        """The framed actors, in target order."""
        return tuple(target.actor for target in self.targets)

    def request(self, elapsed_s: float) -> ControlRequest:
        """A frame request with every target; it does not change over the step."""
        return self._request("frame", targets=tuple(target.framing() for target in self.targets))

    def describe(self) -> str:
        """'frame A and B'."""
        names = self.actors()
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
        return f"frame {listed}"


BEHAVIOR = FrameBehavior
