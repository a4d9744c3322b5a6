"""The gimbal release of manual mode: NO_CONTROL replaces speeds each tick until control is taken back."""

from __future__ import annotations

from lookout.gimbal import commands as c
from lookout.gimbal.control_process import SharedState
from lookout.gimbal.fake import FakeGimbal
from lookout.gimbal.interface import SpeedCommand


def test_shared_state_carries_the_release_to_the_control_process() -> None:
    shared, _ = SharedState.create()
    assert shared.homing() is None
    shared.set_released(True)
    control = shared.homing()
    assert control is not None
    assert all(axis.mode == c.Mode.NO_CONTROL for axis in control.axes)
    shared.set_released(False)
    assert shared.homing() is None
    shared.set_homing((1.0, 2.0, 3.0), 10.0)
    homing = shared.homing()
    assert homing is not None
    assert homing.axes[2].mode == c.Mode.ANGLE


def test_fake_gimbal_records_the_release() -> None:
    gimbal = FakeGimbal()
    gimbal.release(True)
    gimbal.set_speed(SpeedCommand())
    assert gimbal.released
    gimbal.release(False)
    assert not gimbal.released
