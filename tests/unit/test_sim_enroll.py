"""Whom `lookout sim` enrolls: given boxes, the ground truth, or walking in by the actor's kind; and an
error naming any actor never enrolled."""

from __future__ import annotations

import numpy as np
import pytest

from lookout.errors import ConfigError
from lookout.observations import Detection
from lookout.sim.camera import CropView, VirtualCamera
from lookout.sim.enroll import Enroller, plan_enrollment, unenrolled_error
from lookout.sim.footage import WorldFrame
from lookout.sim.session import default_crop
from lookout.vision.base import Frame

CAMERA = VirtualCamera((1280, 720), 90.0, (640, 360))
VIEW = CropView(100, 50)


class Detector:
    def __init__(self, detections: list[Detection]) -> None:
        self.detections = detections

    def detect(self, frame: Frame) -> list[Detection]:
        return self.detections


def _world(index: int, truth: tuple[float, float, float, float] | None = None) -> WorldFrame:
    return WorldFrame(index, np.zeros((720, 1280, 3), np.uint8), truth)


def test_plan_gives_boxes_then_truth_then_walk_in() -> None:
    actors = (("red", "person"), ("blue", "person"), ("bike", "bicycle"))
    plan = plan_enrollment(actors, {"blue": (1.0, 2.0, 3.0, 4.0)}, annotated=True)
    assert plan.truth_actor == "red"
    assert plan.walk_in == (("bike", "bicycle"),)
    assert plan_enrollment(actors, {}, annotated=False).walk_in == actors
    with pytest.raises(ConfigError, match="green"):
        plan_enrollment(actors, {"green": (1.0, 2.0, 3.0, 4.0)}, annotated=False)


def test_walk_in_takes_a_detection_of_the_actors_kind_not_one_already_claimed() -> None:
    person = Detection((100.0, 100.0, 30.0, 90.0), 0.9, "person")
    other = Detection((300.0, 120.0, 30.0, 90.0), 0.8, "person")
    bike = Detection((400.0, 150.0, 60.0, 60.0), 0.7, "bicycle")
    plan = plan_enrollment((("rider", "bicycle"), ("a", "person"), ("b", "person")), {}, annotated=False)
    enroller = Enroller(plan, CAMERA, Detector([person, other, bike]), first_index=0)
    image = np.zeros((360, 640, 3), np.uint8)
    got = enroller(_world(0), image, VIEW, {})
    assert got == {"rider": bike.box, "a": person.box, "b": other.box}  # a person is never a bicycle
    # the first person is enrolled and tracked there: only the other one may walk in as b
    again = enroller(_world(1), image, VIEW, {"rider": bike.box, "a": person.box})
    assert again == {"b": other.box}


def test_given_boxes_on_the_first_frame_and_truth_when_seen() -> None:
    plan = plan_enrollment(
        (("red", "person"), ("blue", "person")), {"blue": (600.0, 300.0, 20.0, 60.0)}, True
    )
    enroller = Enroller(plan, CAMERA, Detector([]), first_index=5)
    image = np.zeros((360, 640, 3), np.uint8)
    assert enroller(_world(5, None), image, VIEW, {}) == {"blue": (500.0, 250.0, 20.0, 60.0)}
    assert enroller(_world(6, (700.0, 300.0, 20.0, 60.0)), image, VIEW, {"blue": None}) == {
        "red": (600.0, 250.0, 20.0, 60.0)
    }


def test_the_unenrolled_error_names_each_actor_and_the_remedy() -> None:
    plan = plan_enrollment((("red", "person"), ("bike", "bicycle")), {}, annotated=False)
    message = str(unenrolled_error(["bike"], plan))
    assert "bike (bicycle)" in message
    assert "--enroll ACTOR=X,Y,W,H" in message


@pytest.mark.parametrize(
    ("world", "crop"),
    [
        ((1280, 720), (640, 360)),
        ((352, 288), (176, 98)),
        ((640, 240), (320, 180)),
        ((300, 100), (150, 84)),
        ((400, 100), (178, 100)),
    ],
)
def test_the_default_crop_is_16_9_and_fits(world: tuple[int, int], crop: tuple[int, int]) -> None:
    assert default_crop(world) == crop
    VirtualCamera(world, 90.0, default_crop(world))  # fits: no error
