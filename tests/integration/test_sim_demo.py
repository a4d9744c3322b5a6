"""`lookout demo` end to end: vtest.avi from opencv-doc, models, the demo script, the emulated gimbal."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from lookout.cli import main


@pytest.fixture(autouse=True)
def _needs_apt() -> None:
    if shutil.which("apt-get") is None or shutil.which("dpkg-deb") is None:
        pytest.skip("the demo footage comes from Debian's opencv-doc package (needs apt-get and dpkg-deb)")


def _lines(path: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.mark.slow
def test_demo_in_sim_time_enrolls_the_first_walker_and_follows_the_script(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--in-process", "--limit", "60", "--out", str(out), "--no-video"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["gimbal"] == "in-process"
    frames = _lines(out / "frames.jsonl")
    assert len(frames) == 60
    assert frames[0]["actors"]  # a walker already in view is enrolled on the first frame
    behaviors = [f["behavior"] for f in frames]
    assert behaviors[0].startswith("demo 1/3: frame")
    assert any(b.startswith("demo 2/3: pan") for b in behaviors)  # the 4 s timer fired
    assert len(_lines(out / "telemetry.jsonl")) == 60 * 8
    assert (out / "speed_traces.png").is_file()


@pytest.mark.slow
def test_demo_over_a_pty_drives_the_emulator_through_the_driver(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--limit", "30", "--out", str(out), "--no-video"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["gimbal"] == "pty"
    assert _lines(out / "frames.jsonl")  # real time: frames that fall behind are skipped
    ticks = _lines(out / "telemetry.jsonl")
    assert ticks
    assert all(set(t) >= {"t", "imu_angles", "joint_angles", "command"} for t in ticks)
