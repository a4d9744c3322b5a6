"""The take folder written by LookOut on fakes, read back, and replayed: with no change the commands
come back exactly, with a change they differ."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest

from lookout.audio.speaker import FakeSpeaker
from lookout.camera.replay import FakeCamera
from lookout.errors import CameraError, ConfigError, DataError
from lookout.gimbal.fake import FakeGimbal
from lookout.runtime.clock import FakeClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.lookout_state import DaemonOptions
from lookout.runtime.replay import apply_sets, controller_config, load_take, replay, replay_metrics
from lookout.runtime.take import TAKE_FILES, TakeRecorder, default_take_folder
from lookout.script.loader import parse_script
from lookout.settings import Settings
from lookout.vision.embedders import HistogramEmbedder
from tests.unit.test_daemon_loop import PERSON, SCRIPT, StandingPerson, _enroll, _images, run_for


async def _moving(clock: FakeClock, gimbal: FakeGimbal, seconds: float, step: float = 0.02) -> None:
    """Advance the clock, the fake gimbal turning at the speed last sent (telemetry every step)."""
    for _ in range(round(seconds / step)):
        await run_for(clock, step, step)
        gimbal.advance(step)


async def _record_take(folder: Path) -> None:
    clock = FakeClock()
    gimbal = FakeGimbal(clock)
    lo = LookOut(
        Settings(), parse_script(SCRIPT), FakeCamera(_images(200), clock, fps=20.0), gimbal,
        None, FakeSpeaker(), clock, StandingPerson(), embedder=HistogramEmbedder(),
        options=DaemonOptions(camera_restarts=0), take=TakeRecorder(folder),
    )  # fmt: skip
    async with lo:
        await run_for(clock, 0.2)
        await asyncio.wait_for(_enroll(lo, clock, PERSON), 5.0)
        await _moving(clock, gimbal, 0.3)
        lo.command("automatic")
        await _moving(clock, gimbal, 1.5)
        lo.hear("cut to blue")  # the cue: on to the hold step
        await _moving(clock, gimbal, 0.5)


@pytest.fixture(scope="module")
def take_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("takes") / "take"
    asyncio.run(_record_take(folder))
    return folder


def test_the_take_has_every_file_and_every_line_parses(take_folder: Path) -> None:
    for name in TAKE_FILES:
        assert (take_folder / name).stat().st_size > 0, name
    info = json.loads((take_folder / "take.json").read_text())
    assert info["script"]["name"] == "unit"
    assert {"settings", "controller", "options", "versions", "started", "ended", "dropped_frames"} <= set(
        info
    )
    assert info["camera_frames"] >= info["frames"]
    lines = {
        name: [json.loads(line) for line in (take_folder / name).read_text().splitlines()]
        for name in ("frames.jsonl", "telemetry.jsonl", "events.jsonl")
    }
    records = lines["frames.jsonl"]
    inputs = [(r["kind"], r["value"]) for r in records if r["type"] == "input"]
    assert inputs == [("start", None), ("command", "automatic"), ("hear", "cut to blue")]
    assert [r["actor"] for r in records if r["type"] == "enroll"] == ["person"]
    frames = [r for r in records if r["type"] == "frame"]
    assert info["frames"] == len(frames) > 20
    assert {f["runner"]["step"] for f in frames} == {0, 1}
    assert any(f["sent"] and abs(f["command"][0]) > 0.5 for f in frames)
    assert all(f["telemetry"] is not None and "weights" in f["controller"] for f in frames)
    assert [f["video_frame"] for f in frames] == list(range(len(frames)))
    assert any("enrolled" in e["text"] for e in lines["events.jsonl"])
    assert all(len(s["sent"]) == 3 for s in lines["telemetry.jsonl"])


def test_replaying_with_nothing_changed_reproduces_every_command(take_folder: Path) -> None:
    take = load_take(take_folder)
    frames = replay(take, controller_config(take.info["controller"], None))
    metrics = replay_metrics(frames)
    assert metrics["frames"] == len(take.frames)
    assert metrics["max_command_diff_dps"] < 1e-6
    assert metrics["automatic_frames"] > 10


def test_a_changed_leniency_cap_changes_the_commands(take_folder: Path) -> None:
    take = load_take(take_folder)
    changed, _ = apply_sets(take.info["controller"], take.info["settings"], ["control.eta_x=0.2"])
    assert changed["eta"][0] == 0.2
    assert changed["eta"][1] == take.info["controller"]["eta"][1]
    metrics = replay_metrics(replay(take, controller_config(changed, None)))
    assert metrics["max_command_diff_dps"] > 1e-3
    standard = replay_metrics(replay(take, controller_config(take.info["controller"], "standard")))
    assert standard["max_command_diff_dps"] > 1e-3


def test_bad_sets_name_what_is_wrong() -> None:
    controller = {"eta": [0.05, 0.01], "pid_yaw": {"kp": 2.5}}
    with pytest.raises(ConfigError, match=r"SECTION\.KEY=VALUE"):
        apply_sets(controller, {}, ["eta_x=0.1"])
    with pytest.raises(ConfigError, match="no setting 'etta'"):
        apply_sets(controller, {}, ["control.etta=0.1"])
    assert apply_sets(controller, {}, ["control.pid_yaw.kp=3"])[0]["pid_yaw"]["kp"] == 3
    with pytest.raises(ConfigError, match="controller settings"):
        controller_config({"eta": [-1.0, 0.01]}, None)


def test_a_take_cut_off_mid_line_still_loads(take_folder: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "take.json").write_text((take_folder / "take.json").read_text())
    text = (take_folder / "frames.jsonl").read_text()
    (cut / "frames.jsonl").write_text(text[: len(text) // 2])  # a crash mid-write
    take = load_take(cut)
    assert 0 < len(take.frames) < len(load_take(take_folder).frames)
    assert (
        replay_metrics(replay(take, controller_config(take.info["controller"], None)))["max_command_diff_dps"]
        < 1e-6
    )
    with pytest.raises(DataError, match="not a take folder"):
        load_take(tmp_path)


def test_a_take_folder_is_never_reused(take_folder: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="already holds a take"):
        TakeRecorder(take_folder)
    first = default_take_folder(tmp_path)
    first.mkdir()
    assert default_take_folder(tmp_path) != first


async def test_an_unopenable_camera_is_named_first_when_enrolment_times_out() -> None:
    clock = FakeClock()
    broken = FakeCamera([], clock, error=CameraError("cannot open camera 0: no such device, file or stream"))
    lo = LookOut(
        Settings(), parse_script(SCRIPT), broken, FakeGimbal(clock), None, FakeSpeaker(), clock,
        StandingPerson(), embedder=HistogramEmbedder(), options=DaemonOptions(camera_restarts=0),
    )  # fmt: skip
    async with lo:
        with pytest.raises(CameraError, match=r"^cannot open camera 0: .*; so person could not be enrolled"):
            await lo.enroll("person", timeout_s=0.3)


async def test_a_reloaded_script_is_in_the_take_and_replays_exactly(tmp_path: Path) -> None:
    clock = FakeClock()
    gimbal = FakeGimbal(clock)
    lo = LookOut(
        Settings(), parse_script(SCRIPT), FakeCamera(_images(200), clock, fps=20.0), gimbal,
        None, FakeSpeaker(), clock, StandingPerson(), embedder=HistogramEmbedder(),
        options=DaemonOptions(camera_restarts=0), take=TakeRecorder(tmp_path / "take"),
    )  # fmt: skip
    other = json.loads(json.dumps(SCRIPT))
    other["name"] = "other"
    other["scripts"][0]["steps"][0]["behavior"]["targets"][0]["at"] = [0.7, 0.45]
    async with lo:
        await run_for(clock, 0.2)
        await asyncio.wait_for(_enroll(lo, clock, PERSON), 5.0)
        lo.command("automatic")
        await _moving(clock, gimbal, 0.8)
        lo.reload_script(parse_script(other))
        lo.command("automatic")
        await _moving(clock, gimbal, 0.8)
    take = load_take(tmp_path / "take")
    kinds = [r["kind"] for r in take.records if r["type"] == "input"]
    assert kinds == ["start", "command", "command", "reload", "command"]  # the reload goes manual first
    metrics = replay_metrics(replay(take, controller_config(take.info["controller"], None)))
    assert metrics["max_command_diff_dps"] < 1e-6
    late = [f for f in take.frames if f["runner"]["request"] and f["runner"]["request"]["targets"]]
    assert late[-1]["runner"]["request"]["targets"][0]["at"] == [0.7, 0.45]


def test_a_failed_guide_video_write_is_kept_even_when_later_writes_succeed(tmp_path: Path) -> None:
    import threading

    from lookout.camera.base import CameraFrame
    from lookout.control.controller import Controller
    from lookout.observations import ActorObservation, FrameObservation
    from lookout.script.runner import ScriptRunner

    take = TakeRecorder(tmp_path / "take")
    take.begin({})
    later = threading.Event()
    calls: list[int] = []

    def write(image: object) -> None:
        calls.append(len(calls))
        if len(calls) == 1:
            later.wait(5.0)  # still running while the next frame is queued
            raise OSError("disk full")

    assert take._video is not None
    take._video.write = write  # type: ignore[method-assign]
    runner = ScriptRunner(parse_script(SCRIPT))
    runner.start(0.0)
    out = runner.command(0.0, "automatic")
    observation = FrameObservation(0.0, (640, 360), {"person": ActorObservation("person", PERSON)})
    output = Controller().update(0.0, out.request, observation)
    for _ in range(2):
        take.frame(CameraFrame(0.0, _images(1)[0]), observation, None, out, output,
                   clock_t=0.0, sent=True, holds=())  # fmt: skip
    later.set()
    take.close("test")
    assert calls == [0, 1]
    assert json.loads((tmp_path / "take" / "take.json").read_text())["guide_video_error"] == "disk full"
