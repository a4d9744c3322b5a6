"""Tells the operator when an enrolled actor is lost or its identity uncertain, and when it is back."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from lookout.observations import FrameObservation
from lookout.runtime.events import Severity

LOST_AFTER_S = 1.0
"""An actor not visible for longer than this is announced lost."""
FOUND_AFTER_S = 0.5
"""An actor announced lost is announced found once it has been visible again for this long, so a
flickering track is not announced on every flicker."""

Announcement = tuple[Severity, str]


@dataclass(slots=True)
class ActorWatch:
    """Announcements about the enrolled actors from each frame, on frame time: "lost X" once X has not
    been visible (ActorObservation.visible: lost, recovering, uncertain, or held on an estimate, what
    control does not follow) for more than `lost_after_s`, then "found X" once it has been visible again
    for `found_after_s`; each once per loss."""

    lost_after_s: float = LOST_AFTER_S
    found_after_s: float = FOUND_AFTER_S
    _unsure_since: dict[str, float] = field(default_factory=dict)
    _sure_since: dict[str, float] = field(default_factory=dict)
    _announced: set[str] = field(default_factory=set)

    def observe(self, observation: FrameObservation, actors: Iterable[str]) -> list[Announcement]:
        """What to say after this frame about the enrolled `actors`, in their order."""
        t = observation.t
        said: list[Announcement] = []
        for actor in actors:
            if observation.actor(actor).visible:
                self._unsure_since.pop(actor, None)
                since = self._sure_since.setdefault(actor, t)
                if actor in self._announced and t - since >= self.found_after_s:
                    self._announced.discard(actor)
                    said.append(("info", f"found {actor}"))
                continue
            self._sure_since.pop(actor, None)
            since = self._unsure_since.setdefault(actor, t)
            if actor not in self._announced and t - since > self.lost_after_s:
                self._announced.add(actor)
                said.append(("warning", f"lost {actor}"))
        return said

    @property
    def lost(self) -> frozenset[str]:
        """The actors announced lost and not yet found again."""
        return frozenset(self._announced)
