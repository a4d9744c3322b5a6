"""The tracker's time base: frame timestamps in seconds, the same behaviour at any frame rate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lookout.annotations import DEFAULT_FPS, fps_from_path
from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.tracking.config import TUNED_FPS, TrackerConfig
from lookout.tracking.smoothing import BoxSmoother
from lookout.tracking.tracker import Tracker

FRAME = (640, 360)
LOOK = np.eye(8, dtype=np.float32)[:1]


def _walk(k: float) -> Box:
    return (100.0 + 40.0 * k, 100.0, 40.0, 100.0)  # 40 px per second


def _smoothed(fps: float, repeat: int = 1) -> tuple[Box, Box]:
    """A jittery detector on a walker for 2 s at `fps`, each box given `repeat` times at `repeat` x fps;
    (the last smoothed box, the prediction for 2.5 s)."""
    cfg = TrackerConfig()
    smoother = BoxSmoother(
        _walk(0), 0.0, cfg.smooth_process_noise, cfg.smooth_measurement_noise, cfg.independent_s
    )
    for k in range(1, int(2 * fps) + 1):
        x, y, w, h = _walk(k / fps)
        for c in range(repeat):
            box = smoother.update((x + (4.0 if k % 2 else -4.0), y, w, h), k / fps + c / (repeat * fps))
    return box, smoother.predicted(2.5)


def test_above_the_tuned_rate_the_smoothed_box_does_not_depend_on_the_frame_rate() -> None:
    at_tuned, _ = _smoothed(30.0)
    for fps in (60.0, 90.0):
        assert _smoothed(fps)[0] == pytest.approx(at_tuned, abs=1.5)
    # a frame repeated three times at three times the rate is one box's worth of information
    assert _smoothed(30.0, repeat=3)[0] == pytest.approx(at_tuned, abs=1.0)
    for fps in (30.0, 60.0, 90.0):  # the speed in px/s too: 0.5 s ahead, despite the last box's 4 px jitter
        assert _smoothed(fps)[1] == pytest.approx(_walk(2.5), abs=10.0)


def test_a_frame_repeated_at_three_times_the_rate_is_smoothed_exactly_like_the_one_frame() -> None:
    # Every fifth frame has no detection (coasting); each original frame's first copy is compared.
    cfg = TrackerConfig()

    def first_copies(repeat: int) -> list[Box]:
        smoother = BoxSmoother(
            _walk(0), 0.0, cfg.smooth_process_noise, cfg.smooth_measurement_noise, cfg.independent_s
        )
        out = []
        for k in range(1, 61):
            x, y, w, h = _walk(k / 30.0)
            box = (x + (4.0 if k % 2 else -4.0), y, w, h)
            for c in range(repeat):
                t = k / 30.0 + c / (repeat * 30.0)
                answer = smoother.coast(t) if k % 5 == 0 else smoother.update(box, t)
                if c == 0:
                    out.append(answer)
        return out

    assert np.asarray(first_copies(3)) == pytest.approx(np.asarray(first_copies(1)), abs=1e-6)


def test_below_the_tuned_rate_a_frame_is_smoothed_as_one_look() -> None:
    # The same jittery boxes, one per frame, at 10 fps and at the tuned rate: smoothed alike per frame.
    cfg = TrackerConfig()
    last = {}
    for fps in (10.0, TUNED_FPS):
        smoother = BoxSmoother(
            _walk(0), 0.0, cfg.smooth_process_noise, cfg.smooth_measurement_noise, cfg.independent_s
        )
        for k in range(1, 61):
            x, y, w, h = _walk(k / 10.0)  # 4 px per frame
            box = smoother.update((x + (4.0 if k % 2 else -4.0), y, w, h), k / fps)
        last[fps] = box
    assert last[10.0] == pytest.approx(last[TUNED_FPS], abs=0.5)


@pytest.mark.parametrize("fps", [10.0, 30.0, 60.0, 90.0])
def test_coasting_lasts_coast_s_from_the_tuned_rate_up_and_as_many_looks_below(fps: float) -> None:
    tracker = Tracker(TrackerConfig(coast_s=0.3))
    tracker.enroll("red", _walk(0), LOOK, t=0.0)
    tracker.update([Detection(_walk(0.1), 0.9)], LOOK, FRAME, t=1 / fps)
    updates = range(1, 3 * int(fps))
    states = [tracker.update([], LOOK[:0], FRAME, t=(k + 1) / fps)["red"].state for k in updates]
    held = states.index("lost")
    # unmatched for 0.3 s, then lost; below TUNED_FPS each frame is one look and counts as 1 / TUNED_FPS
    assert held == round(0.3 * max(fps, TUNED_FPS))


def test_frame_times_must_increase() -> None:
    tracker = Tracker()
    tracker.enroll("red", _walk(0), LOOK, t=5.0)
    tracker.update([Detection(_walk(0), 0.9)], LOOK, FRAME, t=5.1)
    with pytest.raises(DataError, match="not after the previous update"):
        tracker.update([Detection(_walk(0), 0.9)], LOOK, FRAME, t=5.1)
    with pytest.raises(DataError, match="finite"):
        tracker.update([], LOOK[:0], FRAME, t=float("nan"))


def test_an_actor_enrolled_on_a_later_frame_than_one_still_being_tracked_waits_for_it() -> None:
    # The pipelined daemon enrolls on frame n+1 before it associates frame n.
    tracker = Tracker(TrackerConfig(coast_s=0.3))
    tracker.update([], LOOK[:0], FRAME, t=0.9)
    tracker.enroll("red", _walk(0), LOOK, t=1.1)
    out = tracker.update([Detection(_walk(0), 0.9)], LOOK, FRAME, t=1.0)["red"]
    assert out.state == "tracked"
    assert tracker.update([], LOOK[:0], FRAME, t=1.1)["red"].state == "tracked"


def test_the_frame_rate_comes_from_the_path(tmp_path: Path) -> None:
    assert fps_from_path(tmp_path / "uav123_10fps" / "group3_2") == 10.0
    assert fps_from_path(tmp_path / "clips_12.5fps") == 12.5
    assert fps_from_path(tmp_path / "otb" / "Woman") == DEFAULT_FPS == 30.0


def test_a_just_lost_actor_waits_one_tuned_frame_before_it_competes_again() -> None:
    # At 90 fps the two frames after a loss show nearly the scene it was lost in: no new evidence.
    tracker = Tracker(TrackerConfig())
    tracker.enroll("red", _walk(0), LOOK, t=0.0)
    dt = 1 / 90
    k = 1
    while tracker.update([], LOOK[:0], FRAME, t=k * dt)["red"].state != "lost":
        k += 1
    lost_at = k * dt
    states = []
    for j in range(1, 4):
        states.append(tracker.update([Detection(_walk(0), 0.9)], LOOK, FRAME, t=(k + j) * dt)["red"].state)
    assert states[:2] == ["lost", "lost"]  # 1/90 and 2/90 s after the loss
    assert states[2] == "recovering"  # 1/30 s after it
    assert (k + 3) * dt - lost_at == pytest.approx(TrackerConfig().recovery_wait_s)
