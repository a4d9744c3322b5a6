"""Operator events: what the runtime says out loud (speech feedback, monitor, take log)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Severity = Literal["info", "warning", "error"]

SEVERITY_RANK: dict[Severity, int] = {"info": 0, "warning": 1, "error": 2}
"""Severities in increasing order of urgency."""


class OperatorEvent(BaseModel):
    """One message for the operator at clock time `t` (s), e.g. "camera lost" or "cue: cut to blue"."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    t: float
    severity: Severity = "info"
    text: str = Field(min_length=1)
    source: str = Field("", description="the task or component that raised it")

    def at_least(self, severity: Severity) -> bool:
        """True when this event is as urgent as `severity` or more."""
        return SEVERITY_RANK[self.severity] >= SEVERITY_RANK[severity]
