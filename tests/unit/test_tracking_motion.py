"""Camera motion: estimated from real pixel shifts, and predictions moved with it before association."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from lookout.observations import ActorObservation, Detection
from lookout.tracking.config import TrackerConfig
from lookout.tracking.motion import IDENTITY, CameraMotion, warp_box
from lookout.tracking.tracker import Tracker


def _update(tracker: Tracker, *args: Any, **kwargs: Any) -> dict[str, ActorObservation]:
    """One update a tenth of a second after the tracker's last (10 fps)."""
    now = tracker.now if tracker.now is not None else 0.0
    return tracker.update(*args, t=now + 0.1, **kwargs)


def _texture(seed: int = 0, size: tuple[int, int] = (360, 640)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 255, size=(size[0] // 8, size[1] // 8, 3), dtype=np.uint8)
    return np.repeat(np.repeat(small, 8, axis=0), 8, axis=1)


def test_a_pan_is_measured_in_full_size_pixels() -> None:
    scene = _texture()
    motion = CameraMotion(width=320)
    assert np.allclose(motion.update(scene[:, 40:600]), IDENTITY)  # the first frame: no motion yet
    shifted = motion.update(scene[:, 24:584])  # the camera turned left: the scene moves 16 px right
    assert shifted[0, 2] == pytest.approx(16.0, abs=1.0)
    assert shifted[1, 2] == pytest.approx(0.0, abs=1.0)
    assert np.allclose(shifted[:, :2], np.eye(2), atol=0.02)


def test_a_blank_frame_gives_no_motion() -> None:
    motion = CameraMotion()
    blank = np.zeros((360, 640, 3), np.uint8)
    motion.update(blank)
    assert np.allclose(motion.update(blank), IDENTITY)


def test_boxes_move_and_scale_with_the_camera() -> None:
    zoom = np.array([[2.0, 0.0, 10.0], [0.0, 2.0, 0.0]])
    assert warp_box((10, 10, 20, 40), zoom) == pytest.approx((30, 20, 40, 80))
    pan = np.array([[1.0, 0.0, -8.0], [0.0, 1.0, 3.0]])
    assert warp_box((100, 100, 20, 40), pan) == pytest.approx((92, 103, 20, 40))


def test_a_tracked_actor_survives_a_fast_pan_only_with_compensation() -> None:
    config = TrackerConfig(camera_motion=True)
    encoding = np.eye(8, dtype=np.float32)[:1]

    def follow(with_motion: bool) -> set[str]:
        tracker = Tracker(config)
        states = set()
        tracker.enroll("red", (300, 100, 20, 60), encoding[0])
        pan = np.array([[1.0, 0.0, -30.0], [0.0, 1.0, 0.0]])  # the camera pans: 30 px a frame
        for t in range(1, 6):
            dets = [Detection((300 - 30 * t, 100, 20, 60), 0.9)]
            _update(tracker, dets, encoding, (640, 360), motion=pan if with_motion else None)
            states.add(tracker.status("red").state)
        return states

    assert follow(True) == {"tracked"}
    assert "lost" in follow(False)  # its prediction stayed behind: no IoU with where it is
