"""Closed-loop metrics on hand-made records and motion profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lookout.control.request import FramingTarget
from lookout.sim.metrics import (
    FrameRecord,
    actor_metrics,
    camera_metrics,
    framing_error,
    in_leniency,
    transition_windows,
)

TARGET = FramingTarget("a", (0.5, 0.5), (0.1, 0.1))
SIZE = (640, 360)


def _record(t: float, box: tuple[float, float, float, float] | None, framed: bool = True) -> FrameRecord:
    return FrameRecord(t, SIZE, {"a": box}, (TARGET,) if framed else ())


def _box_with_point(x: float, y: float) -> tuple[float, float, float, float]:
    # tracked point = (centre x, 20 % below top) in fractions; box 20 x 50 px
    return (x * 640 - 10, y * 360 - 10, 20.0, 50.0)


def test_framing_error_is_fraction_of_diagonal() -> None:
    assert framing_error((0.5, 0.5), TARGET, SIZE) == 0.0
    assert framing_error((1.0, 0.5), TARGET, SIZE) == pytest.approx(320 / math.hypot(640, 360))


def test_leniency_ellipse() -> None:
    assert in_leniency((0.59, 0.5), TARGET)
    assert not in_leniency((0.58, 0.58), TARGET)


def test_actor_metrics_counts_only_visible_frames() -> None:
    records = [
        _record(0.0, _box_with_point(0.5, 0.5)),
        _record(0.1, _box_with_point(0.65, 0.5)),  # in frame, outside leniency
        _record(0.2, _box_with_point(1.2, 0.5)),  # out of frame
        _record(0.3, None),  # hidden in the world: not counted
        _record(0.4, _box_with_point(0.5, 0.5), framed=False),  # visible, not framed by the behavior
    ]
    m = actor_metrics(records, "a")
    assert m.visible_frames == 4
    assert m.in_frame_ratio == pytest.approx(3 / 4)
    assert m.framed_frames == 3
    assert m.in_leniency_ratio == pytest.approx(1 / 3)
    errs = [0.0, 0.15 * 640 / math.hypot(640, 360), 0.7 * 640 / math.hypot(640, 360)]
    assert m.framing_error_mean == pytest.approx(np.mean(errs))
    assert m.framing_error_p95 == pytest.approx(np.percentile(errs, 95))


def test_camera_metrics_of_constant_speed_and_constant_accel() -> None:
    t = np.arange(0, 2, 1 / 80)
    steady = camera_metrics(t, np.stack([10 * t, 0 * t], axis=1).tolist())
    assert steady.speed_rms_dps == pytest.approx(10.0)
    assert steady.accel_rms_dps2 == pytest.approx(0.0, abs=1e-6)
    assert steady.jerk_rms_dps3 == pytest.approx(0.0, abs=1e-3)
    ramp = camera_metrics(t, np.stack([0 * t, 3 * t * t], axis=1).tolist(), [(0.5, 1.0)])
    assert ramp.accel_rms_dps2 == pytest.approx(6.0)
    assert ramp.transition_peak_accel_dps2 == pytest.approx(6.0)
    assert ramp.jerk_max_dps3 == pytest.approx(0.0, abs=1e-2)


def test_a_speed_step_shows_as_jerk() -> None:
    t = np.arange(0, 2, 1 / 80)
    angle = np.where(t < 1.0, 0.0, 20.0 * (t - 1.0))
    m = camera_metrics(t, np.stack([angle, 0 * t], axis=1).tolist())
    assert m.jerk_max_dps3 > 1000.0


def test_transition_windows_skip_the_first_behavior() -> None:
    records = [
        FrameRecord(0.0, SIZE, {}, (), behavior_started=True, transition_s=1.0),
        FrameRecord(0.1, SIZE, {}, ()),
        FrameRecord(2.0, SIZE, {}, (), behavior_started=True, transition_s=1.5),
        FrameRecord(5.0, SIZE, {}, (), behavior_started=True, transition_s=0.0),
    ]
    assert transition_windows(records) == [(2.0, 3.5), (5.0, 5.5)]
