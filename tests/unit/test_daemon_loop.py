"""The daemon's wiring on fakes and the fake clock: manual until told, stalls, camera loss, gimbal failure."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import AsyncIterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

from lookout.audio.speaker import FakeSpeaker
from lookout.camera.base import CameraFrame
from lookout.camera.replay import FakeCamera
from lookout.errors import CameraError, ConfigError, DataError
from lookout.gimbal.fake import FakeGimbal
from lookout.observations import Box, Detection
from lookout.runtime.clock import FakeClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.lookout_state import DaemonOptions, script_phrases
from lookout.runtime.perception import Perception
from lookout.script.loader import parse_script
from lookout.settings import Settings
from lookout.tracking.pipeline import TrackingPipeline
from lookout.vision.base import Frame
from lookout.vision.embedders import HistogramEmbedder

SCRIPT = {
    "lookout_script_version": 1,
    "name": "unit",
    "actors": [{"id": "person", "kind": "person"}],
    "scripts": [{"id": "main", "steps": [
        {"behavior": {"type": "frame", "transition_s": 0.5,
                      "targets": [{"actor": "person", "at": [0.3, 0.45], "leniency": [0.05, 0.05]}]},
         "until": {"type": "speech", "phrase": "cut to blue"}},
        {"behavior": {"type": "hold"}},
    ]}],
}  # fmt: skip
PERSON: Box = (300.0, 100.0, 40.0, 120.0)


class StandingPerson:
    """A detector stand-in: one person at PERSON in every pass; blocks while `gate` is clear."""

    def __init__(self) -> None:
        self.gate = threading.Event()
        self.gate.set()
        self.calls = 0
        self.present = True
        """False: the person walked behind something (no detection)."""

    def detect(self, frame: Frame, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        self.calls += 1
        self.gate.wait(10.0)
        return [Detection(PERSON, 0.9, "person")] if self.present else []


def _images(n: int) -> list[Frame]:
    image = np.full((360, 640, 3), 90, np.uint8)
    image[100:220, 300:340] = (40, 40, 200)
    return [image] * n


async def run_for(clock: FakeClock, seconds: float, step: float = 0.02) -> None:
    """Advance the fake clock in steps, letting executor work (real threads) finish between them."""
    for _ in range(round(seconds / step)):
        await clock.advance(step)
        await asyncio.sleep(0.002)


Parts = tuple[LookOut, FakeGimbal, FakeSpeaker, StandingPerson]


def _lookout(
    clock: FakeClock,
    frames: int = 400,
    microphone: Any = None,
    recogniser: Any = None,
    on_frame: Any = None,
    **options: object,
) -> Parts:
    gimbal = FakeGimbal(clock)
    speaker = FakeSpeaker()
    detector = StandingPerson()
    camera = FakeCamera(_images(frames), clock, fps=20.0)
    lo = LookOut(
        Settings(),
        parse_script(SCRIPT),
        camera,
        gimbal,
        microphone,
        speaker,
        clock,
        detector,
        recogniser=recogniser,
        embedder=HistogramEmbedder(),
        options=DaemonOptions(camera_restarts=0, **options),  # type: ignore[arg-type]
        on_frame=on_frame,
    )
    return lo, gimbal, speaker, detector


async def test_manual_until_automatic_then_turns_toward_the_actor() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, _ = _lookout(clock)
    async with lo:
        await run_for(clock, 0.2)
        enrolled = await asyncio.wait_for(_enroll(lo, clock, PERSON), 5.0)
        assert enrolled == PERSON
        await run_for(clock, 1.0)
        assert gimbal.commands, "the control task posts speeds"
        assert all(c.yaw_dps == 0 and c.pitch_dps == 0 for _, c in gimbal.commands)
        assert gimbal.released
        assert lo.state.mode == "manual"
        lo.command("automatic")
        await run_for(clock, 1.5)
        assert lo.state.mode == "automatic"
        assert not gimbal.released
        # the person stands at x = 0.5 and is wanted at 0.3: the camera turns right (positive yaw)
        assert max(c.yaw_dps for _, c in gimbal.commands) > 1.0
        lo.command("manual")
        await run_for(clock, 0.1)
        assert gimbal.last_command.yaw_dps == 0
        assert gimbal.released
    assert gimbal.closed
    assert any("enrolled" in s for s in speaker.said)
    assert len(speaker.said) >= 3  # ready, enrolled, the mode switches


async def _enroll(lo: LookOut, clock: FakeClock, box: Box) -> Box:
    task = asyncio.ensure_future(lo.enroll("person", box=box))
    while not task.done():
        await run_for(clock, 0.05)
    return task.result()


async def test_inference_stall_holds_the_gimbal_until_results_return() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, detector = _lookout(clock, inference_deadline_s=0.5)
    async with lo:
        await run_for(clock, 0.2)
        await _enroll(lo, clock, PERSON)
        lo.command("automatic")
        await run_for(clock, 1.0)
        assert max(c.yaw_dps for _, c in gimbal.commands) > 0.5
        detector.gate.clear()
        await run_for(clock, 1.0)
        assert "inference" in lo.state.holds
        assert gimbal.last_command.yaw_dps == 0
        assert any("inference stalled" in s for s in speaker.said)
        detector.gate.set()
        await run_for(clock, 1.0)
        assert "inference" not in lo.state.holds
        assert gimbal.last_command.yaw_dps > 0
        assert any("tracking resumed" in s for s in speaker.said)


async def test_camera_that_stops_delivering_makes_the_gimbal_safe() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, _ = _lookout(clock, frames=30)
    async with lo:
        await run_for(clock, 0.2)
        await _enroll(lo, clock, PERSON)
        lo.command("automatic")
        await run_for(clock, 3.0)
        reason = await asyncio.wait_for(lo.wait(), 1.0)
        assert "capture" in reason
        assert gimbal.closed
        assert gimbal.released
        assert gimbal.last_command.yaw_dps == 0
        assert lo.state.mode == "safe_stop"
    assert any("camera lost" in s for s in speaker.said)


async def test_fatal_gimbal_event_runs_the_safe_stop() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, _ = _lookout(clock)
    async with lo:
        await run_for(clock, 0.2)
        gimbal.push_event("fatal", "gimbal control process died", fatal=True)
        await run_for(clock, 0.2)
        assert lo.supervisor.safe_stop_reason is not None
        assert gimbal.closed
        assert gimbal.last_command.yaw_dps == 0
    assert any("gimbal control process died" in s for s in speaker.said)


async def test_a_stalled_host_reported_by_the_driver_is_said_out_loud() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, _ = _lookout(clock)
    async with lo:
        await run_for(clock, 0.2)
        gimbal.push_event("host_stalled", "gimbal stopped and released: LookOut itself stalled")
        gimbal.push_event("host_recovered", "LookOut's heartbeat is back; gimbal control resumed")
        await run_for(clock, 0.2)
    assert any("LookOut itself stalled" in s for s in speaker.said)
    assert any("heartbeat is back" in s for s in speaker.said)


async def test_bad_enrollment_is_refused_with_a_clear_error() -> None:
    clock = FakeClock()
    lo, gimbal, _, _ = _lookout(clock)
    async with lo:
        with pytest.raises(ConfigError, match="no actor 'nobody'"):
            await lo.enroll("nobody", box=PERSON)
        with pytest.raises(DataError, match="no area"):
            await lo.enroll("person", box=(1.0, 1.0, 0.0, 5.0))
        with pytest.raises(DataError, match="not both"):
            await lo.enroll("person", box=PERSON, point=(3.0, 3.0))
        with pytest.raises(DataError, match="finite"):
            await lo.enroll("person", point=(float("nan"), 3.0))
    assert all(c.yaw_dps == 0 for _, c in gimbal.commands)


async def test_enroll_without_frames_times_out_as_a_camera_error() -> None:
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock, frames=0)
    async with lo:
        # the camera's own failure is named first
        with pytest.raises(CameraError, match=r"^camera lost: .*; so person could not be enrolled"):
            await lo.enroll("person", box=PERSON, timeout_s=0.05)


def test_phrases_cover_commands_calls_and_cues() -> None:
    phrases = script_phrases(parse_script(SCRIPT))
    assert phrases[:4] == ("lookout go", "lookout stop", "lookout next", "lookout again")
    assert "cut to blue" in phrases


async def test_stop_while_inference_hangs_still_returns_with_the_gimbal_safe() -> None:
    clock = FakeClock()
    lo, gimbal, _, detector = _lookout(clock)
    try:
        async with lo:
            await run_for(clock, 0.2)
            detector.gate.clear()
            await run_for(clock, 0.5)
        assert gimbal.closed
        assert gimbal.released
        assert gimbal.last_command.yaw_dps == 0
    finally:
        detector.gate.set()


async def test_an_actor_lost_for_more_than_a_second_is_said_lost_and_found_once() -> None:
    clock = FakeClock()
    lo, gimbal, speaker, detector = _lookout(clock)
    async with lo:
        await run_for(clock, 0.2)
        await _enroll(lo, clock, PERSON)
        lo.command("automatic")
        await run_for(clock, 1.0)
        detector.present = False  # hidden: coasting, held on its look, then lost
        await run_for(clock, 0.9)
        assert "lost person" not in speaker.said  # not yet a second without the person
        await run_for(clock, 1.6)
        assert speaker.said.count("lost person") == 1
        await run_for(clock, 1.5)  # the framing speed's 0.5 s low-pass trails the weight's fade-out
        assert abs(gimbal.last_command.yaw_dps) < 0.5  # the camera holds, it follows no one
        detector.present = True
        await run_for(clock, 3.0)
    assert speaker.said.count("lost person") == 1
    assert speaker.said.count("found person") == 1
    assert speaker.said.index("lost person") < speaker.said.index("found person")


async def test_perception_skips_a_frame_whose_time_does_not_advance() -> None:
    pipeline = TrackingPipeline(StandingPerson(), HistogramEmbedder())
    image = _images(1)[0]
    with ThreadPoolExecutor(max_workers=2) as executor:
        perception = Perception(pipeline, executor)

        async def frames() -> AsyncIterator[CameraFrame]:
            for t in (0.0, 0.05, 0.05, 0.1, 0.08, 0.15):  # a camera repeating or reordering timestamps
                yield CameraFrame(t, image)

        done = perception.request_enroll("person", box=PERSON)
        seen = [obs.t async for _, obs in perception.track(frames())]
        assert done.result() == PERSON
    assert seen == [0.0, 0.05, 0.1, 0.15]


async def test_a_failing_frame_hook_stops_alone_and_is_named() -> None:
    class Broken:
        name = "debug video"

        def __call__(self, *args: object) -> None:
            raise OSError("disk full")

    seen: list[float] = []
    clock = FakeClock()
    lo, _, speaker, _ = _lookout(clock, on_frame=[Broken(), lambda frame, *rest: seen.append(frame.t)])
    async with lo:
        await run_for(clock, 1.0)
    assert len(seen) > 10, "the monitor still gets every frame"
    assert [s for s in speaker.said if "stopped" in s] == ["debug video stopped: disk full"]


async def test_a_held_output_ramps_to_zero_soon_after_results_stop_and_resumes_when_they_return() -> None:
    clock = FakeClock()
    results: list[float] = []
    lo, gimbal, _, detector = _lookout(clock, on_frame=lambda *_: results.append(clock.now()))
    async with lo:
        await run_for(clock, 0.2)
        await _enroll(lo, clock, PERSON)
        lo.command("automatic")
        await run_for(clock, 1.0)
        turning = gimbal.last_command.yaw_dps
        assert turning > 1.0
        detector.gate.clear()  # inference hangs: results stop, well before the inference deadline
        await run_for(clock, 0.6)
        last = results[-1]
        after = [(t, c.yaw_dps) for t, c in gimbal.commands if t > last]
        zero_at = next(t for t, yaw in after if yaw == 0.0)
        # Well inside the 300 ms budget: the default cap (200 ms) and one tick of the daemon's control task.
        assert zero_at - last < 0.25
        ramp = [yaw for t, yaw in after if t < zero_at]
        assert ramp[-1] < 0.5 * max(ramp), "it slows down before zero, it does not jump to it"
        assert all(yaw == 0.0 for t, yaw in after if t >= zero_at), "and stays at zero"
        assert "inference" not in lo.state.holds, "a short stall is not the inference deadline"
        detector.gate.set()
        await run_for(clock, 0.5)
        assert results[-1] > last
        assert gimbal.last_command.yaw_dps > 1.0, "the output is sent again once results return"
