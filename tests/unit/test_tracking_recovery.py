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
