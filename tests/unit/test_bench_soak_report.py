"""The soak's RSS figures: growth (highest sample less the first) and the trend that swings do not inflate."""

from __future__ import annotations

import math

import pytest

from lookout.bench.soak_report import RSS_BUDGET_MIB, _late, _rss


def _samples(mb: list[float]) -> list[tuple[float, float | None, float | None]]:
    return [(60.0 + 5.0 * i, v, None) for i, v in enumerate(mb)]


def test_swings_around_a_flat_level_count_in_growth_but_not_in_the_trend() -> None:
    swinging = [470.0 - 4.0 * math.cos(i) for i in range(360)]  # 30 minutes, every 5 s; starts low
    rss = _rss(_samples(swinging), 1)
    assert rss["growth_mb"] is not None
    assert rss["growth_mb"] > 7.0
    assert rss["trend_mb"] == pytest.approx(0.0, abs=1.5)


def test_a_steady_climb_shows_in_the_trend() -> None:
    climbing = [470.0 + 0.01 * i for i in range(360)]  # 3.6 MiB over 30 minutes
    rss = _rss(_samples(climbing), 1)
    assert rss["trend_mb"] == pytest.approx(3.6 - 0.01 * (6 + 30), abs=0.1)  # window medians, not ends
    assert _rss([], 1)["trend_mb"] is None


def test_the_rss_budget_is_the_issues_10_mb_not_10_mib() -> None:
    assert pytest.approx(9.537, abs=0.001) == RSS_BUDGET_MIB
    rss = _rss(_samples([470.0, 479.8, 475.0]), 1)  # 9.8 MiB = 10.3 MB: over
    assert rss["growth_mb"] is not None
    assert not rss["growth_mb"] < RSS_BUDGET_MIB


@pytest.mark.parametrize(
    ("kind", "zero_ms", "late"),
    [
        ("camera_stall", 280.0, False),
        ("inference_stall", 320.0, True),
        ("noise", 310.0, True),
        ("unplug", None, True),
    ],
)
def test_zero_speed_is_judged_from_the_injection_for_every_kind(
    kind: str, zero_ms: float | None, late: bool
) -> None:
    # The figures after the last result or CONTROL are within the budget: they no longer excuse a late zero.
    fault = {"kind": kind, "needs_zero": True, "zero_ms": zero_ms, "after_last_result_ms": 100.0,
             "after_last_control_ms": 100.0}  # fmt: skip
    assert _late(fault, 0.3) is late
    assert not _late({**fault, "kind": "bad_reload", "needs_zero": False}, 0.3)
