"""The recovery life cycle: lost, recovering with a dynamic R, tracked."""

from __future__ import annotations

from lookout.tracking.config import TrackerConfig
from lookout.tracking.recovery import TrackStatus, step

CFG = TrackerConfig()


def _run(pattern: str, config: TrackerConfig = CFG) -> list[str]:
    status = TrackStatus()
    states = []
    for c in pattern:
        status = step(status, c == "x", config)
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


def test_recovery_lengths_come_from_the_config() -> None:
    cfg = TrackerConfig(short_loss_updates=1, recovery_short=3, recovery_long=5)
    assert cfg.recovery_length(1) == 3
    assert cfg.recovery_length(2) == 5


def test_a_coasting_actor_stays_tracked_through_coast_updates_misses() -> None:
    cfg = TrackerConfig(coast_updates=2)
    assert _run("x..x", cfg) == ["tracked"] * 4
    assert _run("x...", cfg) == ["tracked", "tracked", "tracked", "lost"]


def test_a_loss_after_coasting_counts_the_coasted_updates() -> None:
    status = TrackStatus()
    cfg = TrackerConfig(coast_updates=2, short_loss_updates=2)
    for _ in range(3):
        status = step(status, False, cfg)
    assert status == TrackStatus("lost", lost_updates=3)
    assert cfg.recovery_length(status.lost_updates) == cfg.recovery_long


def test_held_misses_last_template_updates_and_plain_misses_coast_updates() -> None:
    cfg = TrackerConfig(coast_updates=1, template_updates=3)
    status = TrackStatus()
    states = []
    for held in (True, True, True, True):
        status = step(status, False, cfg, held=held)
        states.append(status.state)
    assert states == ["tracked", "tracked", "tracked", "lost"]
    status = step(TrackStatus(), False, cfg, held=True)
    status = step(status, False, cfg, held=False)  # one plain miss after a held one exceeds coast_updates
    assert status.state == "lost"


def test_a_loose_match_makes_the_recovery_last_loose_recovery_length() -> None:
    cfg = TrackerConfig(loose_recovery_length=5)
    status = TrackStatus("lost", lost_updates=2)  # a short loss: R = 2
    states = []
    for loose in (False, True, False, False, False):  # the second match passed the loose gates only
        status = step(status, True, cfg, loose=loose)
        states.append(status.state)
    assert states == ["recovering"] * 4 + ["tracked"]
    assert step(TrackStatus("lost", lost_updates=2), True, cfg, loose=True).needed == 5


def test_a_loose_match_needs_no_more_than_one_when_recovery_is_off() -> None:
    cfg = TrackerConfig.ablated("no_recovery", loose_recovery_length=5)
    assert step(TrackStatus("lost", lost_updates=9), True, cfg, loose=True).state == "tracked"
