"""VirtualCamera: pinhole mapping, clamping at the world edge, box mapping."""

from __future__ import annotations

import numpy as np
import pytest

from lookout.errors import ConfigError
from lookout.sim.camera import VirtualCamera


def test_centre_orientation_centres_the_crop() -> None:
    cam = VirtualCamera((1280, 720), 90.0, (640, 360))
    view = cam.view(0.0, 0.0)
    assert (view.x0, view.y0) == (320, 180)
    assert not view.clamped


def test_yaw_right_and_pitch_down_move_the_crop_by_f_tan() -> None:
    cam = VirtualCamera((1280, 720), 90.0, (640, 360))
    assert cam.focal_px == pytest.approx(640.0)
    view = cam.view(10.0, 5.0)
    assert view.x0 == round(320 + 640 * np.tan(np.radians(10.0)))
    assert view.y0 == round(180 + 640 * np.tan(np.radians(5.0)))


def test_angles_for_inverts_view() -> None:
    cam = VirtualCamera((1280, 720), 70.0, (640, 360))
    yaw, pitch = cam.angles_for(700.0, 300.0)
    view = cam.view(yaw, pitch)
    assert (view.x0 + 320, view.y0 + 180) == (700, 300)


def test_world_edge_clamps_and_reports() -> None:
    cam = VirtualCamera((1280, 720), 90.0, (640, 360))
    view = cam.view(80.0, -80.0)
    assert (view.x0, view.y0) == (640, 0)
    assert view.clamped_x
    assert view.clamped_y
    (_, yaw_hi), _ = cam.angle_limits()
    assert not cam.view(yaw_hi - 0.1, 0.0).clamped
    assert cam.view(yaw_hi + 1.0, 0.0).clamped


def test_crop_and_box_mapping_agree() -> None:
    world = np.zeros((720, 1280, 3), np.uint8)
    world[300:340, 700:720] = 255
    cam = VirtualCamera((1280, 720), 90.0, (640, 360))
    view = cam.view(3.0, -2.0)
    crop = cam.crop(world, view)
    assert crop.shape == (360, 640, 3)
    x, y, w, h = cam.world_to_crop((700.0, 300.0, 20.0, 40.0), view)
    assert crop[int(y) + 1, int(x) + 1, 0] == 255
    assert crop[int(y) - 1, int(x) - 1, 0] == 0
    assert cam.crop_to_world((x, y, w, h), view) == (700.0, 300.0, 20.0, 40.0)


def test_bad_sizes_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="crop size"):
        VirtualCamera((320, 240), 90.0, (640, 360))
    with pytest.raises(ConfigError, match="field of view"):
        VirtualCamera((1280, 720), 190.0)
    cam = VirtualCamera((1280, 720))
    with pytest.raises(ConfigError, match="world frame"):
        cam.crop(np.zeros((10, 10, 3), np.uint8), cam.view(0, 0))
