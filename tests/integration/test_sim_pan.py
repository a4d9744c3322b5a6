"""`lookout sim` turns a pan's signed yaw over the emulated SimpleBGC gimbal (right by 180, left by 270), and
runs it end to end through the MAVLink driver and its emulator on real UDP in real time."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.cli import main


def _video(path: Path, frames: int) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (320, 180))
    rng = np.random.default_rng(0)
    for _ in range(frames):
        writer.write(rng.integers(0, 255, (180, 320, 3), dtype=np.uint8))
    writer.release()
    return path


def _script(path: Path, yaw_deg: float, speed_dps: float = 60.0) -> Path:
    script = {
        "lookout_script_version": 1,
        "name": "pan",
        "actors": [],
        "scripts": [
            {
                "id": "main",
                "steps": [{"behavior": {"type": "pan", "yaw_deg": yaw_deg, "speed_dps": speed_dps}}],
            }
        ],
    }
    path.write_text(json.dumps(script))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("yaw_deg", [180.0, -270.0])
def test_sim_pan_ends_on_its_signed_goal(tmp_path: Path, yaw_deg: float) -> None:
    out = tmp_path / "out"
    code = main(
        [
            "sim",
            "--video",
            str(_video(tmp_path / "world.avi", 110)),
            "--script",
            str(_script(tmp_path / "pan.json", yaw_deg)),
            "--out",
            str(out),
            "--free-yaw",
            "--no-video",
        ]
    )
    assert code == 0
    ticks = [json.loads(line) for line in (out / "telemetry.jsonl").read_text().splitlines()]
    yaw = np.unwrap(np.radians([tick["imu_angles"][2] for tick in ticks]))
    turned = np.degrees(yaw - yaw[0])
    assert turned[-1] == pytest.approx(yaw_deg, abs=2.0)
    steps = np.diff(turned)
    assert np.all(np.sign(steps[np.abs(steps) > 1e-3]) == np.sign(yaw_deg))  # never the other way
    assert float(np.median(np.diff([t["t"] for t in ticks]))) == pytest.approx(1 / 80, rel=0.05)


@pytest.mark.slow
def test_sim_over_mavlink_pans_to_its_goal(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["sim", "--video", str(_video(tmp_path / "world.avi", 60)), "--out", str(out), "--no-video"]
    args += [
        "--script",
        str(_script(tmp_path / "pan.json", -40.0, speed_dps=30.0)),
        "--protocol",
        "mavlink",
        "--free-yaw",
    ]
    assert main(args) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["gimbal"] == "mavlink in real time"
    ticks = [json.loads(line) for line in (out / "telemetry.jsonl").read_text().splitlines()]
    assert ticks  # telemetry from GIMBAL_DEVICE_ATTITUDE_STATUS over UDP
    yaw = np.array([tick["imu_angles"][2] for tick in ticks])
    turned = yaw - yaw[0]
    assert turned[-1] == pytest.approx(-40.0, abs=3.0)  # left by 40 (real time: the pan's end, give or take)
    assert turned.max() < 1.0  # it turned left, not right first (a real-time overshoot may come back)
    assert min(tick["command"][0] for tick in ticks) < -20.0  # the pan's own speed went over the wire
