"""Each behavior's parameters and the ControlRequest it makes, and the behavior registry."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from behaviors import behavior_types
from behaviors.bank import BankBehavior
from behaviors.frame import DEFAULT_LENIENCY, FrameBehavior, FrameTarget
from behaviors.hold import HoldBehavior
from behaviors.pan import PanBehavior
from behaviors.path import PathBehavior
from lookout.control.request import ControlRequest, FramingTarget, PanMotion


def test_registry_finds_one_module_per_behavior() -> None:
    assert set(behavior_types()) == {"frame", "path", "pan", "bank", "hold"}
    assert behavior_types()["path"] is PathBehavior


def test_frame_requests_every_target_with_common_fields() -> None:
    frame = FrameBehavior(
        targets=(
            FrameTarget(actor="red", at=(0.33, 0.45), leniency=(0.1, 0.06)),
            FrameTarget(actor="blue", at=(0.66, 0.45)),
        ),
        zoom=1.5,
        shake=0.3,
        transition_s=2.0,
    )
    assert frame.request(5.0) == ControlRequest(
        kind="frame",
        targets=(
            FramingTarget("red", (0.33, 0.45), (0.1, 0.06)),
            FramingTarget("blue", (0.66, 0.45), DEFAULT_LENIENCY),
        ),
        zoom=1.5,
        shake=0.3,
        transition_s=2.0,
    )
    assert frame.actors() == ("red", "blue")
    assert frame.describe() == "frame red and blue"


def test_frame_rejects_the_same_actor_twice() -> None:
    target = FrameTarget(actor="red", at=(0.5, 0.5))
    with pytest.raises(ValidationError, match="target twice"):
        FrameBehavior(targets=(target, target))


@pytest.mark.parametrize(
    ("elapsed", "expected"),
    [
        (-1.0, (0.0, 0.0)),
        (0.0, (0.0, 0.0)),
        (1.0, (0.5, 0.0)),
        (3.0, (1.0, 0.5)),
        (4.0, (1.0, 1.0)),
        (99.0, (1.0, 1.0)),
    ],
)
def test_path_point_moves_in_proportion_to_arc_length(elapsed: float, expected: tuple[float, float]) -> None:
    for pace in ("per_point", "constant_speed"):  # equal segments: both paces agree
        path = PathBehavior(
            actor="red", points=((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)), duration_s=4.0, pace=pace
        )
        assert path.point_at(elapsed) == pytest.approx(expected)


def test_path_spacing_sets_the_speed() -> None:
    """The paper: the distance between successive points says how fast the camera moves there."""
    path = PathBehavior(actor="red", points=((0.1, 0.5), (0.2, 0.5), (0.9, 0.5)), duration_s=2.0)
    assert path.point_at(0.5) == pytest.approx((0.15, 0.5))
    assert path.point_at(1.0) == pytest.approx((0.2, 0.5))
    assert path.point_at(1.5) == pytest.approx((0.55, 0.5))
    slow = (path.point_at(0.6)[0] - path.point_at(0.4)[0]) / 0.2
    fast = (path.point_at(1.6)[0] - path.point_at(1.4)[0]) / 0.2
    assert fast == pytest.approx(7.0 * slow)  # the second gap is 7x the first, in the same time
    even = PathBehavior(
        actor="red", points=((0.1, 0.5), (0.2, 0.5), (0.9, 0.5)), duration_s=2.0, pace="constant_speed"
    )
    assert even.point_at(0.5) == pytest.approx((0.3, 0.5))


def test_path_with_repeated_points_and_its_request() -> None:
    path = PathBehavior(
        actor="red",
        points=((0.2, 0.2), (0.2, 0.2), (0.6, 0.2)),
        duration_s=2.0,
        leniency=(0.1, 0.1),
        pace="constant_speed",
    )
    assert path.point_at(1.0) == pytest.approx((0.4, 0.2))
    assert path.model_copy(update={"pace": "per_point"}).point_at(1.5) == pytest.approx((0.4, 0.2))
    request = path.request(1.0)
    assert request.kind == "frame"
    assert request.targets[0].actor == "red"
    assert request.targets[0].leniency == (0.1, 0.1)
    still = PathBehavior(actor="red", points=((0.3, 0.3), (0.3, 0.3)), duration_s=1.0)
    assert still.point_at(0.5) == (0.3, 0.3)
    assert still.request(0.5).targets[0].leniency == DEFAULT_LENIENCY


def test_pan_requests_a_relative_motion() -> None:
    pan = PanBehavior(yaw_deg=-30.0, pitch_deg=0.0, speed_dps=20.0)
    request = pan.request(1.0)
    assert request.kind == "pan"
    assert request.pan == PanMotion(-30.0, 0.0, 20.0)
    assert pan.describe() == "pan -30 degrees yaw"
    with pytest.raises(ValidationError, match="non-zero yaw_deg or pitch_deg"):
        PanBehavior(yaw_deg=0.0, pitch_deg=0.0, speed_dps=20.0)
    with pytest.raises(ValidationError, match="greater than 0"):
        PanBehavior(yaw_deg=10.0, speed_dps=0.0)


def test_bank_and_hold_requests() -> None:
    bank = BankBehavior(gain=0.5)
    assert bank.request(0.0) == ControlRequest(kind="bank", bank_gain=0.5)
    assert HoldBehavior(shake=0.2).request(3.0) == ControlRequest(kind="hold", shake=0.2)
    assert HoldBehavior().actors() == ()


@pytest.mark.parametrize("zoom", [1.0, 1.5, 2.0])
def test_every_zoom_level_is_accepted(zoom: float) -> None:
    assert HoldBehavior(zoom=zoom).request(0.0).zoom == zoom


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("zoom", 1.2, "not a zoom level"),
        ("shake", 1.5, "less than or equal to 1"),
        ("transition_s", -1, "greater"),
    ],
)
def test_common_fields_are_bounded(field: str, value: float, message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        HoldBehavior.model_validate({field: value})


def test_behaviors_are_frozen() -> None:
    hold = HoldBehavior()
    with pytest.raises(ValidationError):
        hold.zoom = 2.0  # type: ignore[misc]
