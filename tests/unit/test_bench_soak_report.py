"""The soak's RSS figures: growth (highest sample less the first) and the trend that swings do not inflate."""

from __future__ import annotations

import math

import pytest

from lookout.bench.soak_report import _rss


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
