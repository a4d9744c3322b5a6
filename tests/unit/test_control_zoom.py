"""One frame of reference at any zoom: script geometry in star-camera fractions, mapped by S_z for the
controller, the overlay and the cues; automatic zoom by the framed actors' size; the zoom interface."""

from __future__ import annotations

import pytest

from lookout.camera.zoom import FakeZoom, LoggingZoom
from lookout.control.config import ControllerConfig
from lookout.control.controller import Controller
from lookout.control.request import ControlRequest, FramingTarget
from lookout.control.zoom import AutoZoom, star_box, star_view
from lookout.observations import ActorObservation, FrameObservation
from lookout.script.runner import ScriptRunner
from tests.unit.script_support import cue, frame_step, script_file

FRAME = (1000, 1000)


def _obs(t: float, box: tuple[float, float, float, float] | None) -> FrameObservation:
    actor = ActorObservation("red", box) if box is not None else ActorObservation("red", None, "lost")
    return FrameObservation(t, FRAME, {"red": actor})


def test_leniency_radii_scale_with_the_zoom_like_the_required_point() -> None:
    hs = {}
    for zoom in (1.0, 2.0):
        request = ControlRequest("frame", (FramingTarget("red", (0.7, 0.5), (0.1, 0.1)),), zoom=zoom)
        c = Controller(ControllerConfig())
        out = c.update(0.0, request, _obs(0.0, (590.0, 480.0, 20.0, 100.0)))
        if zoom == 2.0:
            assert c.scale == pytest.approx((0.5, 0.5))  # the star frame at 2x: the guide's centre half
            assert out.debug.required["red"] == pytest.approx((0.6, 0.5))
            assert out.debug.zoom == 2.0
        # the actor moves 0.1 of the guide frame: inside a 0.1 ellipse, outside the same one at 2x (0.05)
        hs[zoom] = c.update(0.1, request, _obs(0.1, (690.0, 480.0, 20.0, 100.0))).debug.h["red"][0]
    assert hs[1.0] < 0.1 * ControllerConfig().eta[0]
    assert hs[2.0] == pytest.approx(ControllerConfig().eta[0])


def test_star_view_maps_boxes_into_the_star_frame() -> None:
    box = (600.0, 450.0, 50.0, 100.0)
    assert star_box(box, FRAME, (0.5, 0.5)) == pytest.approx((700.0, 400.0, 100.0, 200.0))
    obs = star_view(_obs(0.0, box), (0.5, 0.5))
    assert obs.actor("red").box == pytest.approx((700.0, 400.0, 100.0, 200.0))
    assert star_view(_obs(0.0, box), (1.0, 1.0)).actor("red").box == box


@pytest.mark.parametrize(("scale", "fires"), [((1.0, 1.0), False), ((0.5, 0.5), True)])
def test_landing_zone_and_size_cues_judge_the_star_frame(scale: tuple[float, float], fires: bool) -> None:
    """At 2x the actor at guide x 0.6 sits at star x 0.7, inside a zone drawn at [0.65, 0.75]."""
    zone = cue("landing_zone", actor="red", zone=[0.65, 0.0, 0.75, 1.0])
    runner = ScriptRunner(script_file(frame_step(until=zone), frame_step()), lambda o: star_view(o, scale))
    runner.start(0.0)
    runner.command(0.0, "automatic")
    out = runner.observe(_obs(0.1, (590.0, 400.0, 20.0, 150.0)))
    assert (out.step_index == 1) is fires
    size = cue("actor_size", actor="red", min_height=0.25)  # 0.15 of the guide frame is 0.3 of the star
    runner = ScriptRunner(script_file(frame_step(until=size), frame_step()), lambda o: star_view(o, scale))
    runner.start(0.0)
    runner.command(0.0, "automatic")
    assert (runner.observe(_obs(0.1, (490.0, 400.0, 20.0, 150.0))).step_index == 1) is fires


def test_auto_zoom_picks_the_level_for_the_target_height_after_a_dwell() -> None:
    auto = AutoZoom((1.0, 1.5, 2.0), dwell_s=1.0)
    scale_y = lambda level: 1.0 / level  # noqa: E731
    assert auto.update(0.0, [0.2], 0.4, scale_y) == 1.0  # 2x would make it 0.4: wait for the dwell
    assert auto.update(0.5, [0.2], 0.4, scale_y) == 1.0
    assert auto.update(1.0, [0.2], 0.4, scale_y) == 2.0
    assert auto.update(1.1, [0.22], 0.4, scale_y) == 2.0  # small changes do not flap
    assert auto.update(1.2, [0.6], 0.4, scale_y) == 1.0  # 1.2 of the star frame: out at once
    assert auto.update(1.3, [], 0.4, scale_y) == 1.0  # nobody seen: keep


def test_a_zoom_auto_behavior_drives_the_controllers_zoom_level() -> None:
    script = script_file(
        {
            "behavior": {
                "type": "frame",
                "zoom": "auto",
                "zoom_height": 0.4,
                "targets": [{"actor": "red", "at": [0.5, 0.5]}],
            }
        }
    )
    request = script.scripts[0].steps[0].behavior.request(0.0)
    assert request.zoom_height == 0.4
    c = Controller()
    levels = [
        c.update(k * 0.1, request, _obs(k * 0.1, (490.0, 400.0, 20.0, 200.0))).debug.zoom for k in range(15)
    ]
    assert levels[0] == 1.0
    assert levels[-1] == 2.0  # 0.2 tall in the guide frame: 0.4 in the star frame at 2x


async def test_zoom_implementations_record_and_log(caplog: pytest.LogCaptureFixture) -> None:
    fake = FakeZoom()
    await fake.set_level(1.5)
    await fake.set_level(2.0)
    assert fake.levels == [1.5, 2.0]
    assert fake.level == 2.0
    logging_zoom = LoggingZoom()
    with caplog.at_level("INFO"):
        await logging_zoom.set_level(1.5)
    assert logging_zoom.level == 1.5
    assert "zoom 1.0x -> 1.5x" in caplog.text
