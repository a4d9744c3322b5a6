"""How much of the last controller output is sent as perception's deliveries age (pure, no clock)."""

from __future__ import annotations

import pytest

from lookout.gimbal.interface import SpeedCommand
from lookout.runtime.freshness import Cadence, held_share, perception_share, scaled


def _cadence(period: float, last: float, n: int = 10) -> Cadence:
    c = Cadence()
    for k in range(n):
        c.delivered(last - (n - 1 - k) * period)
    return c


def test_the_usual_period_is_the_median_interval_so_one_long_gap_does_not_change_it() -> None:
    c = _cadence(0.1, 1.0)
    c.delivered(3.0)  # one stall
    assert c.period == pytest.approx(0.1)


def test_the_share_is_full_while_on_time_then_falls_linearly_to_zero_at_three_periods() -> None:
    assert held_share(0.075, 0.05, 0.2) == 1.0  # 1.5 periods: still on time
    assert held_share(0.1125, 0.05, 0.2) == pytest.approx(0.5)
    assert held_share(0.151, 0.05, 0.2) == 0.0


def test_a_slow_stream_is_capped_so_zero_never_comes_later_than_the_cap() -> None:
    assert held_share(0.1, 0.3, 0.2) == 1.0  # hold at most half the cap
    assert held_share(0.15, 0.3, 0.2) == pytest.approx(0.5)
    assert held_share(0.2, 0.3, 0.2) == 0.0
    assert held_share(0.2, None, 0.2) == 0.0  # no usual period yet


def test_results_of_a_frozen_cameras_backlog_are_not_fresh() -> None:
    results, frames = _cadence(0.1, 2.0), _cadence(0.066, 1.5)  # the last frame came 0.5 s ago
    assert perception_share(2.0, 2.0, results, frames, 0.2) == 0.0
    frames.delivered(2.0)
    assert perception_share(2.0, 2.0, results, frames, 0.2) == 1.0


def test_scaling_a_speed_keeps_its_direction() -> None:
    assert scaled(SpeedCommand(10.0, -4.0, 2.0), 0.5) == SpeedCommand(5.0, -2.0, 1.0)
    assert scaled(SpeedCommand(10.0, -4.0, 2.0), 1.0) == SpeedCommand(10.0, -4.0, 2.0)
