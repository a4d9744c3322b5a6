"""The daemon's options, its state snapshot, and the phrases a script file listens for."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.observations import FrameObservation
from lookout.runtime.state import Mode
from lookout.script.model import COMMAND_NAMES, ScriptFile


class DaemonOptions(BaseModel):
    """Rates, deadlines and failure policies of a running LookOut."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    control_hz: float = Field(80.0, gt=0, le=200, description="gimbal control task rate")
    command_ttl_s: float = Field(
        0.2,
        gt=0,
        description="the longest a controller output is sent after the last tracking result or camera frame"
        " (it ramps down after 1.5 usual periods and is zero after 3, or after this, whichever is sooner)",
    )
    inference_deadline_s: float = Field(1.5, gt=0, description="no tracking result this long: stalled")
    camera_timeout_s: float = Field(1.0, gt=0, description="no camera frame this long: camera lost")
    watchdog_period_s: float = Field(0.05, gt=0)
    camera_restarts: int = Field(3, ge=0, description="reopen a failed camera this many times")
    camera_backoff_s: float = Field(0.5, ge=0)
    embedder: Literal["histogram", "cnn", "fused"] | None = Field(
        None,
        description="appearance embedder (default: settings vision.embedder); the tracker's gates follow it",
    )
    end_of_footage: Literal["lost", "stop"] = Field(
        "lost", description="a camera stream that ends: camera lost (live), or stop (replayed footage)"
    )


class LookOutState(BaseModel):
    """A snapshot of a running LookOut."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)

    mode: Mode
    script_id: str | None
    step: int
    behavior: str
    holds: tuple[str, ...] = Field(description="why the gimbal is held still: camera, inference, gimbal...")
    released: bool = Field(description="control handed back to the gimbal board")
    enrolled: tuple[str, ...]
    frames: int
    results: int
    observation: FrameObservation | None
    telemetry: Telemetry | None
    command: SpeedCommand = Field(description="the controller's latest speed (sent unless held)")


def script_phrases(script: ScriptFile) -> tuple[str, ...]:
    """Every phrase the file listens for: commands, call phrases, then speech cues, without repeats."""
    phrases = [script.commands.phrase(name) for name in COMMAND_NAMES]
    phrases += [s.call_phrase for s in script.scripts if s.call_phrase]
    phrases += [p for s in script.scripts for step in s.steps if step.until for p in step.until.phrases()]
    return tuple(dict.fromkeys(phrases))
