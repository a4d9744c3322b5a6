"""`lookout bench pipeline --set FIELD=VALUE`: overrides are typed and checked against TrackerConfig."""

from __future__ import annotations

import argparse

import pytest

from lookout.bench.pipeline import _override
from lookout.errors import ConfigError
from lookout.tracking.config import TrackerConfig


def test_values_are_read_as_int_float_or_string() -> None:
    assert _override("coast_updates=0") == ("coast_updates", 0)
    assert _override("max_iou_cost=0.6") == ("max_iou_cost", 0.6)
    assert _override("iou_reference=last") == ("iou_reference", "last")


def test_malformed_override_is_refused() -> None:
    with pytest.raises(argparse.ArgumentTypeError, match="FIELD=VALUE"):
        _override("coast_updates")


def test_unknown_field_is_named() -> None:
    with pytest.raises(ConfigError, match="coasting"):
        TrackerConfig.ablated("full", **dict([_override("coasting=1")]))
