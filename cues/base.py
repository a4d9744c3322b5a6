"""What every cue shares: the inputs it watches and the watcher that says when it has fired."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

from pydantic import ConfigDict, Field

from lookout.observations import FrameObservation
from lookout.script.fields import ScriptPart, Seconds, require_type

TIME_EPSILON_S = 1e-9
"""Slack on time comparisons, so 0.1 + 0.2 seconds counts as 0.3."""


@dataclass(frozen=True, slots=True)
class CueInput:
    """One input to a watcher at time `t`: a frame's observations, a heard phrase (normalised), or neither."""

    t: float
    observation: FrameObservation | None = None
    phrase: str | None = None


class CueWatcher(ABC):
    """Watches one step's cue from the step's start; `update` says whether the cue has fired."""

    @abstractmethod
    def update(self, inp: CueInput) -> bool:
        """Feed one input; True when the cue fires on it."""


class Cue(ScriptPart):
    """A cue ending one step; subclasses fix `type` and make the watcher."""

    model_config = ConfigDict(json_schema_extra=require_type)

    type: str

    phrase_fields: ClassVar[tuple[str, ...]] = ()
    """Names of the fields holding phrases this cue listens for (read by the phrase check)."""

    def actors(self) -> tuple[str, ...]:
        """The actor ids this cue refers to, in order."""
        return ()

    def phrases(self) -> tuple[str, ...]:
        """The normalised phrases this cue listens for."""
        return tuple(str(getattr(self, name)) for name in self.phrase_fields)

    @abstractmethod
    def watch(self, start_t: float) -> CueWatcher:
        """A fresh watcher for a step that began at `start_t`."""

    @abstractmethod
    def describe(self) -> str:
        """A few words to speak to the operator when the cue fires."""


class ConditionCue(Cue):
    """A cue on what the tracker sees: fires once its condition has held continuously for `after_s`.

    The condition is judged on each frame's observations from the step's start (never before), so a
    condition already true when the step starts fires on the first frame after it when `after_s` is 0.
    Inputs without observations only let time pass.
    """

    after_s: Seconds = Field(0.0, description="Seconds the condition must hold without a break")

    @abstractmethod
    def holds(self, observation: FrameObservation) -> bool:
        """Whether the condition holds in this frame."""

    def watch(self, start_t: float) -> CueWatcher:
        """A watcher that times how long the condition has held."""
        return _HeldWatcher(self)


class _HeldWatcher(CueWatcher):
    def __init__(self, cue: ConditionCue) -> None:
        self._cue = cue
        self._since: float | None = None

    def update(self, inp: CueInput) -> bool:
        if inp.observation is not None:
            if not self._cue.holds(inp.observation):
                self._since = None
            elif self._since is None:
                self._since = inp.observation.t
        return self._since is not None and inp.t - self._since >= self._cue.after_s - TIME_EPSILON_S
