"""The recovery life cycle: lost, recovering with a dynamic span, tracked; durations in seconds."""

from __future__ import annotations

import pytest

from lookout.errors import ConfigError
from lookout.tracking.config import TUNED_FPS, TrackerConfig
from lookout.tracking.recovery import TrackStatus, step

CFG = TrackerConfig()
DT = 1 / TUNED_FPS  # the tuned rate: the paper's R = 2 and 4 matches, a short loss of 4 updates


def _run(pattern: str, config: TrackerConfig = CFG, dt: float = DT) -> list[str]:
    status = TrackStatus()
    states = []
    for c in pattern:
        status = step(status, c == "x", config, dt)
        states.append(status.state)
    return states


def test_a_miss_loses_a_tracked_actor() -> None:
    assert _run("xx.") == ["tracked", "tracked", "lost"]


def test_short_loss_needs_two_sequential_matches() -> None:
    assert _run("....xx") == ["lost"] * 4 + ["recovering", "tracked"]


def test_long_loss_needs_four_sequential_matches() -> None:
    assert _run(".....xxxx") == ["lost"] * 5 + ["recovering"] * 3 + ["tracked"]


def test_a_miss_during_recovery_loses_the_actor_again() -> None:
    states = _run(".....xx.xxxx")
    assert states[5:] == [
        "recovering",
        "recovering",
        "lost",
        "recovering",
        "recovering",
        "recovering",
        "tracked",
    ]


def test_r_is_fixed_when_the_recovery_starts() -> None:
    # a short loss starts a recovery of R = 2 even though the lost count passes 4 during it
    assert _run("....xx")[-1] == "tracked"


def test_no_recovery_ablation_accepts_one_match() -> None:
    assert _run("......x", TrackerConfig.ablated("no_recovery"))[-1] == "tracked"


def test_recovery_spans_come_from_the_config() -> None:
    cfg = TrackerConfig(short_loss_s=0.1, recovery_short_s=0.2, recovery_long_s=0.4)
    assert cfg.recovery_span(0.1) == 0.2
    assert cfg.recovery_span(0.2) == 0.4


def test_a_coasting_actor_stays_tracked_while_unmatched_for_up_to_coast_s() -> None:
    cfg = TrackerConfig(coast_s=2 * DT)
    assert _run("x..x", cfg) == ["tracked"] * 4
    assert _run("x...", cfg) == ["tracked", "tracked", "tracked", "lost"]


def test_a_loss_after_coasting_counts_the_coasted_time() -> None:
    status = TrackStatus()
    cfg = TrackerConfig(coast_s=2 * DT, short_loss_s=2 * DT)
    for _ in range(3):
        status = step(status, False, cfg, DT)
    assert status.state == "lost"
    assert status.unseen_s == pytest.approx(3 * DT)
    assert cfg.recovery_span(status.unseen_s) == cfg.recovery_long_s


def test_held_misses_last_template_s_and_plain_misses_coast_s() -> None:
    cfg = TrackerConfig(coast_s=DT, template_s=3 * DT)
    status = TrackStatus()
    states = []
    for held in (True, True, True, True):
        status = step(status, False, cfg, DT, held=held)
        states.append(status.state)
    assert states == ["tracked", "tracked", "tracked", "lost"]
    status = step(TrackStatus(), False, cfg, DT, held=True)
    status = step(status, False, cfg, DT, held=False)  # a plain miss after a held one exceeds coast_s
    assert status.state == "lost"


def test_a_loose_match_makes_the_recovery_span_loose_recovery_s() -> None:
    cfg = TrackerConfig(loose_recovery_s=4 * DT)
    status = TrackStatus("lost", unseen_s=2 * DT)  # a short loss: a span of DT
    states = []
    for loose in (False, True, False, False, False):  # the second match passed the loose gates only
        status = step(status, True, cfg, DT, loose=loose)
        states.append(status.state)
    assert states == ["recovering"] * 4 + ["tracked"]
    assert step(TrackStatus("lost", unseen_s=2 * DT), True, cfg, DT, loose=True).needed_s == 4 * DT


def test_a_loose_match_needs_no_more_than_one_when_recovery_is_off() -> None:
    cfg = TrackerConfig.ablated("no_recovery", loose_recovery_s=0.5)
    assert step(TrackStatus("lost", unseen_s=0.9), True, cfg, DT, loose=True).state == "tracked"


@pytest.mark.parametrize("repeat", [1, 3, 6])
def test_the_life_cycle_is_the_same_at_any_frame_rate(repeat: int) -> None:
    # Every frame repeated `repeat` times at `repeat` times the rate: the same state per original frame.
    cfg = TrackerConfig.ablated("full")
    pattern = "x....xx.x.......xxxxxxx...xx..........x.xxxxxxxxx"
    reference = _run(pattern, cfg)
    fast = _run("".join(c * repeat for c in pattern), cfg, DT / repeat)
    assert fast[repeat - 1 :: repeat] == reference


def test_a_negative_duration_is_rejected() -> None:
    with pytest.raises(ConfigError, match="coast_s must be at least 0 seconds"):
        TrackerConfig(coast_s=-1)
