"""A whole simulator session over a synthetic annotated sequence, with a blob finder standing in for the
tracker (unit test of the loop, runner, controller and emulated gimbal wiring; never for figures)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.control.controller import Controller
from lookout.errors import ConfigError
from lookout.observations import ActorObservation, Box, Detection, FrameObservation
from lookout.recording import read_mjpeg
from lookout.script.loader import load_script
from lookout.settings import REPO_ROOT
from lookout.sim.camera import VirtualCamera
from lookout.sim.footage import SequenceFootage
from lookout.sim.gimbals import SteppedGimbal, emulator_config, motion_limits
from lookout.sim.parts import RunnerAdapter, controller_config, read_debug
from lookout.sim.session import Ablation, Parts, SimOptions, simulate
from lookout.vision.base import Frame

SCRIPT = load_script(REPO_ROOT / "examples" / "sim-frame-person.json")


def _write_sequence(folder: Path, n: int = 40) -> None:
    (folder / "img").mkdir(parents=True)
    rows = ["frame,file,x,y,w,h,present,clipped"]
    rng = np.random.default_rng(0)
    for i in range(n):
        image = np.full((360, 640, 3), 40, np.uint8)
        x, y = 300 + 4 * i, 120
        present = not 25 <= i < 28
        if present:
            image[y : y + 60, x : x + 20] = 255
        name = f"img/{i:04d}.png"
        cv2.imwrite(str(folder / name), image + rng.integers(0, 5, image.shape, dtype=np.uint8))
        rows.append(f"{i + 1},{name},{x + 1},{y + 1},20,60,1,0" if present else f"{i + 1},{name},,,,,0,0")
    (folder / "annotations.csv").write_text("\n".join(rows) + "\n")


class BlobPipeline:
    def __init__(self) -> None:
        self.actor = ""

    def enroll(self, actor: str, frame: Frame, box: Box, t: float) -> None:
        self.actor = actor

    def process(self, frame: Frame, t: float) -> FrameObservation:
        ys, xs = np.nonzero(frame[:, :, 0] > 200)
        size = (frame.shape[1], frame.shape[0])
        if xs.size == 0:
            return FrameObservation(t, size, {self.actor: ActorObservation(self.actor, None, "lost")})
        box = (float(xs.min()), float(ys.min()), float(np.ptp(xs) + 1), float(np.ptp(ys) + 1))
        return FrameObservation(t, size, {self.actor: ActorObservation(self.actor, box)})


class NoDetector:
    def detect(self, frame: Frame) -> list[Detection]:
        return []


async def _factory(
    ablate: Ablation, start: tuple[float, float], camera: VirtualCamera, options: SimOptions, fps: float
) -> Parts:
    limits = camera.angle_limits()
    gimbal = SteppedGimbal(emulator_config(start, *limits), motion_limits(*limits))
    return Parts(
        BlobPipeline(),
        RunnerAdapter(SCRIPT),
        Controller(controller_config(ablate, camera)),
        gimbal,
        NoDetector(),
        (("person", "person"),),
        read_debug,
    )


@pytest.mark.parametrize("compare", [False, True])
async def test_session_writes_every_output_and_keeps_the_actor_framed(tmp_path: Path, compare: bool) -> None:
    _write_sequence(tmp_path / "seq")
    footage = SequenceFootage(tmp_path / "seq", fps=10.0)
    options = SimOptions(crop_size=(320, 240), world_hfov_deg=80.0, compare=compare)
    runs = await simulate(footage, tmp_path / "out", options, _factory)
    assert [r.label for r in runs] == (["full", "standard"] if compare else ["full"])
    out = tmp_path / "out"
    metrics = json.loads((out / "metrics.json").read_text())
    person = metrics["actors"]["person"]
    assert person["visible_frames"] == 37
    assert person["in_frame_ratio"] == 1.0
    assert person["framing_error_p95"] < 0.2
    assert set(metrics["camera"]) >= {
        "speed_rms_dps",
        "accel_rms_dps2",
        "jerk_rms_dps3",
        "jerk_max_dps3",
        "transition_peak_accel_dps2",
    }
    assert metrics["camera"]["speed_rms_dps"] > 0.5  # the camera followed the walker
    ticks = (out / "telemetry.jsonl").read_text().splitlines()
    assert len(ticks) == 40 * 8
    assert len((out / "frames.jsonl").read_text().splitlines()) == 40
    assert sum(1 for _ in read_mjpeg(out / "annotated.mjpeg")) == 40
    assert (out / "speed_traces.png").stat().st_size > 0
    if compare:
        assert (out / "standard" / "metrics.json").is_file()


async def test_an_actor_never_enrolled_is_an_error_naming_it(tmp_path: Path) -> None:
    _write_sequence(tmp_path / "seq", n=12)
    footage = SequenceFootage(tmp_path / "seq", fps=10.0)

    async def two_actors(
        ablate: Ablation, start: tuple[float, float], camera: VirtualCamera, options: SimOptions, fps: float
    ) -> Parts:
        parts = await _factory(ablate, start, camera, options, fps)
        parts.actors = (("person", "person"), ("cyclist", "bicycle"))
        return parts

    options = SimOptions(crop_size=(320, 240), world_hfov_deg=80.0, video=False, plots=False)
    with pytest.raises(ConfigError, match=r"cyclist \(bicycle\)"):
        await simulate(footage, tmp_path / "out", options, two_actors)
    assert (tmp_path / "out" / "metrics.json").is_file()  # the run's outputs are kept
