"""`lookout sim` turns a pan's signed yaw over the emulated SimpleBGC gimbal: right by 180, left by 270."""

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


def _script(path: Path, yaw_deg: float) -> Path:
    script = {
        "lookout_script_version": 1,
        "name": "pan",
        "actors": [],
        "scripts": [
            {"id": "main", "steps": [{"behavior": {"type": "pan", "yaw_deg": yaw_deg, "speed_dps": 60}}]}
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
