"""Hold: keep the camera still (stabilised), framing nobody."""

from __future__ import annotations

from typing import Literal

from behaviors.base import Behavior


class HoldBehavior(Behavior):
    """Hold the camera where it points; only stabilisation (and any shake) runs."""

    type: Literal["hold"] = "hold"


BEHAVIOR = HoldBehavior
