"""Tick statistics and the shared-memory slots the control process reads."""

from __future__ import annotations

import pytest

from lookout.gimbal.control_process import SharedState
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.ticker import TickStats


def test_tick_stats_counts_missed_ticks_and_errors() -> None:
    stats = TickStats(0.0125)
    t = 0.0
    for period in [0.0125] * 50 + [0.025] + [0.0130] * 49:
        t += period
        stats.record(t)
    summary = stats.summary()
    assert summary["missed_ticks"] == 1
    assert summary["period_max_abs_error_ms"] == pytest.approx(12.5)
    assert 0.49 < summary["period_p99_abs_error_ms"] < 12.5
    assert stats.summary(since=t - 0.1)["missed_ticks"] == 0


def test_tick_stats_keep_the_newest_ticks_in_a_fixed_ring() -> None:
    stats = TickStats(0.0125, keep=4)
    stats.extend([1.0, 2.0, 3.0])
    assert stats.times.tolist() == [1.0, 2.0, 3.0]
    stats.extend([4.0, 5.0, 6.0])
    assert stats.times.tolist() == [3.0, 4.0, 5.0, 6.0]
    assert stats.summary()["ticks"] == 4
    before = stats._ring
    stats.extend(float(t) for t in range(7, 100))
    assert stats._ring is before, "the ring is allocated once and never grows"
    assert stats.times.tolist() == [96.0, 97.0, 98.0, 99.0]


def test_shared_state_roundtrip_and_never_spins_on_a_stalled_writer() -> None:
    shared, _fd = SharedState.create()
    assert shared.request() is None
    shared.post_request(SpeedCommand(yaw_dps=3.0, pitch_dps=-1.0), 12.5)
    assert shared.request() == (SpeedCommand(yaw_dps=3.0, pitch_dps=-1.0), 12.5)
    shared.post_telemetry(13.0, (1.0, 2.0, 3.0))
    telemetry = shared.telemetry()
    assert telemetry is not None
    assert telemetry.joint_angles == (1.0, 2.0, 3.0)
    shared.array[0] += 1.0  # a writer preempted half way through a request
    assert shared.request() == (SpeedCommand(yaw_dps=3.0, pitch_dps=-1.0), 12.5)  # the last good one
    shared.set_homing((0.0, 5.0, 0.0), 30.0)
    home = shared.homing()
    assert home is not None
    assert home.pitch.angle_deg == pytest.approx(5.0)
    shared.set_homing(None)
    assert shared.homing() is None
    generation, _ = shared.link()
    shared.set_link(True)
    assert shared.link() == (generation + 1, True)
    assert not shared.stopping
    shared.stop()
    assert shared.stopping
