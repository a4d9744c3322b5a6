"""How much of the last controller output is still sent as perception's deliveries (frames, results) age.

The controller's output is only as good as the newest image behind it. While frames and tracking
results keep coming at their usual rate it is sent in full; once one of them is late it is ramped down,
so a hiccup under load slows the camera rather than jerking it, and it reaches zero a few delivery
periods after the last delivery, never later than the cap. When deliveries resume, so does the output.
"""

from __future__ import annotations

import statistics
from collections import deque

from lookout.gimbal.interface import SpeedCommand

HOLD_PERIODS = 1.5
"""A delivery up to this many usual periods late is on time: the output is sent in full."""
ZERO_PERIODS = 3.0
"""This many usual periods after the last delivery the output is zero (or at the cap, if sooner)."""


class Cadence:
    """When a stream of deliveries last came and its usual period (median of the last `keep` intervals)."""

    def __init__(self, keep: int = 16) -> None:
        self.last: float | None = None
        self.period: float | None = None
        """The usual interval between deliveries; None before two of them."""
        self._intervals: deque[float] = deque(maxlen=keep)

    def delivered(self, t: float) -> None:
        """A delivery came at clock time `t`."""
        if self.last is not None and t > self.last:
            self._intervals.append(t - self.last)
            self.period = statistics.median(self._intervals)  # once a delivery, not on every control tick
        self.last = t


def held_share(age: float, period: float | None, cap_s: float) -> float:
    """The share (0-1) of the last output to send `age` s after the delivery it rests on.

    1 up to HOLD_PERIODS usual periods (at most half the zero time), then falling linearly to 0 at
    ZERO_PERIODS periods or `cap_s`, whichever is sooner; with no usual period yet, 1 up to half the cap.
    """
    zero_at = cap_s if period is None else min(cap_s, ZERO_PERIODS * period)
    hold = zero_at / 2 if period is None else min(HOLD_PERIODS * period, zero_at / 2)
    if age <= hold:
        return 1.0
    if age >= zero_at:
        return 0.0
    return (zero_at - age) / (zero_at - hold)


def perception_share(now: float, result_t: float, results: Cadence, frames: Cadence, cap_s: float) -> float:
    """The share of the output made from the result at `result_t` to send at `now`: the smaller of what
    the result's age and the newest camera frame's age allow (a frozen camera's backlog of results is
    not fresh news)."""
    share = held_share(now - result_t, results.period, cap_s)
    if frames.last is not None:
        share = min(share, held_share(now - frames.last, frames.period, cap_s))
    return share


def scaled(speed: SpeedCommand, share: float) -> SpeedCommand:
    """`speed` times `share` on every axis."""
    if share >= 1.0:
        return speed
    return SpeedCommand(speed.yaw_dps * share, speed.pitch_dps * share, speed.roll_dps * share)
