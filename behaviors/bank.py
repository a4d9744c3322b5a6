"""Bank: roll the camera with the operator's turns, like an aircraft dipping a wing."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from behaviors.base import Behavior
from lookout.control.request import ControlRequest


class BankBehavior(Behavior):
    """Roll the camera by `gain` times the turn the IMU measures (negative banks the other way)."""

    type: Literal["bank"] = "bank"
    gain: float = Field(1.0, ge=-2.0, le=2.0, description="Roll per unit of measured turn")

    def request(self, elapsed_s: float) -> ControlRequest:
        """A bank request with this gain."""
        return self._request("bank", bank_gain=self.gain)

    def describe(self) -> str:
        """'bank, gain G'."""
        return f"bank, gain {self.gain:g}"


BEHAVIOR = BankBehavior
