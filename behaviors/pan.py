"""Pan: turn the camera by a fixed angle from where the step began, at a fixed speed."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from behaviors.base import Behavior
from lookout.control.request import ControlRequest, PanMotion


class PanBehavior(Behavior):
    """Scan the scene: turn by (yaw_deg, pitch_deg) relative to the camera at the step's start."""

    type: Literal["pan"] = "pan"
    yaw_deg: float = Field(0.0, ge=-360.0, le=360.0, description="Yaw to turn, degrees")
    pitch_deg: float = Field(0.0, ge=-90.0, le=90.0, description="Pitch to turn, degrees")
    speed_dps: float = Field(30.0, gt=0.0, le=360.0, description="Turn speed, degrees per second")

    @model_validator(mode="after")
    def _moves(self) -> Self:
        if self.yaw_deg == 0.0 and self.pitch_deg == 0.0:
            raise ValueError("a pan needs a non-zero yaw_deg or pitch_deg (use hold to keep still)")
        return self

    def request(self, elapsed_s: float) -> ControlRequest:
        """A pan request; the controller turns relative to where the step began."""
        return self._request("pan", pan=PanMotion(self.yaw_deg, self.pitch_deg, self.speed_dps))

    def describe(self) -> str:
        """'pan Y degrees yaw[, P pitch]'."""
        parts = [f"{self.yaw_deg:g} degrees yaw"] if self.yaw_deg else []
        parts += [f"{self.pitch_deg:g} degrees pitch"] if self.pitch_deg else []
        return "pan " + " and ".join(parts)


BEHAVIOR = PanBehavior
