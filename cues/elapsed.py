"""Elapsed: fires a fixed time after its step began."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from cues.base import TIME_EPSILON_S, Cue, CueInput, CueWatcher


class ElapsedCue(Cue):
    """Fires on the first input at least `seconds` after the step began."""

    type: Literal["elapsed"] = "elapsed"
    seconds: float = Field(gt=0.0, le=3600.0, description="Seconds the step lasts")

    def watch(self, start_t: float) -> CueWatcher:
        """A watcher with the step's start time."""
        return _TimerWatcher(start_t + self.seconds)

    def describe(self) -> str:
        """'N seconds'."""
        return f"{self.seconds:g} seconds"


class _TimerWatcher(CueWatcher):
    def __init__(self, due_t: float) -> None:
        self._due_t = due_t

    def update(self, inp: CueInput) -> bool:
        return inp.t >= self._due_t - TIME_EPSILON_S


CUE = ElapsedCue
