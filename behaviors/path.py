"""Path: the actor's required point moves along screen points over a duration."""

from __future__ import annotations

import itertools
import math
from typing import Literal

from pydantic import Field

from behaviors.base import Behavior
from behaviors.frame import DEFAULT_LENIENCY
from lookout.control.request import ControlRequest, FramingTarget
from lookout.script.fields import ActorRef, Point, Radii


class PathBehavior(Behavior):
    """Frame `actor` at a required point that travels `points` in `duration_s`.

    With `pace` "per_point" (the paper's path) every segment between successive points takes the same
    time, so far-apart points mean a fast stretch of camera motion and close ones a slow stretch; with
    "constant_speed" progress is proportional to arc length. Before the step starts the point is the first
    one and after `duration_s` it stays on the last.
    """

    type: Literal["path"] = "path"
    actor: ActorRef
    points: tuple[Point, ...] = Field(min_length=2, description="The required point's path, first to last")
    duration_s: float = Field(gt=0.0, le=3600.0, description="Seconds to travel the whole path")
    leniency: Radii | None = Field(None, description="Leniency radii; a tight default when absent")
    pace: Literal["per_point", "constant_speed"] = Field(
        "per_point", description="per_point: equal time per segment (spacing sets speed); constant_speed"
    )

    def actors(self) -> tuple[str, ...]:
        """The one actor on the path."""
        return (self.actor,)

    def point_at(self, elapsed_s: float) -> tuple[float, float]:
        """The required point `elapsed_s` seconds into the step."""
        segments = list(itertools.pairwise(self.points))
        fraction = min(max(elapsed_s / self.duration_s, 0.0), 1.0)
        if fraction >= 1.0:
            return self.points[-1]
        if self.pace == "per_point":
            index, u = divmod(fraction * len(segments), 1.0)
            a, b = segments[int(index)]
            return (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]))
        lengths = [math.dist(a, b) for a, b in segments]
        remaining = fraction * sum(lengths)
        for (a, b), length in zip(segments, lengths, strict=True):
            if length > 0.0 and remaining <= length:
                u = remaining / length
                return (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]))
            remaining -= length
        return self.points[-1]

    def request(self, elapsed_s: float) -> ControlRequest:
        """A frame request for the actor at its point on the path now."""
        target = FramingTarget(self.actor, self.point_at(elapsed_s), self.leniency or DEFAULT_LENIENCY)
        return self._request("frame", targets=(target,))

    def describe(self) -> str:
        """'path for A over N seconds'."""
        return f"path for {self.actor} over {self.duration_s:g} seconds"


BEHAVIOR = PathBehavior
