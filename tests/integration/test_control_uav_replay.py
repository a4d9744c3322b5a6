"""The controller in closed loop over real motion: uav123 group3_2's ground-truth person, seen through a
640x360 crop of the 1280x720 frame (a 90 deg world) that the controller turns, with seeded box noise."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from lookout.control.config import CameraIntrinsics, ControllerConfig
from lookout.control.controller import Controller
from lookout.control.request import ControlRequest, FramingTarget
from lookout.gimbal.interface import Telemetry
from lookout.observations import ActorObservation, FrameObservation

WORLD, CROP, FPS = (1280, 720), (640, 360), 10.0
FOCAL = WORLD[0] / 2.0  # 90 deg horizontal field of view
AT = (0.5, 0.5)


def _rows(tracking_root: Path) -> list[dict[str, str]]:
    path = tracking_root / "uav123_10fps" / "group3_2" / "annotations.csv"
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _replay(rows: list[dict[str, str]], ablation: str, noise_px: float, seed: int = 0) -> dict[str, float]:
    guide = CameraIntrinsics(
        hfov_deg=math.degrees(2 * math.atan(CROP[0] / 2 / FOCAL)),
        vfov_deg=math.degrees(2 * math.atan(CROP[1] / 2 / FOCAL)),
    )
    rng = np.random.default_rng(seed)
    controller = Controller(ControllerConfig(ablation=ablation, guide=guide), seed=seed)  # type: ignore[arg-type]
    request = ControlRequest(kind="frame", targets=(FramingTarget("person", AT, (0.05, 0.05)),))
    first = rows[0]
    yaw = math.degrees(math.atan((float(first["x"]) + float(first["w"]) / 2 - WORLD[0] / 2) / FOCAL))
    pitch = math.degrees(math.atan((float(first["y"]) + 0.2 * float(first["h"]) - WORLD[1] / 2) / FOCAL))
    angles, errors, inside = [], [], []
    for k, row in enumerate(rows):
        t = k / FPS
        x0 = WORLD[0] / 2 + FOCAL * math.tan(math.radians(yaw)) - CROP[0] / 2
        y0 = WORLD[1] / 2 + FOCAL * math.tan(math.radians(pitch)) - CROP[1] / 2
        actors = {}
        if row["present"] == "1":
            x, y, w, h = (float(row[key]) for key in "xywh")
            sx, sy = (x + w / 2 - x0) / CROP[0], (y + 0.2 * h - y0) / CROP[1]
            errors.append(math.hypot((sx - AT[0]) * CROP[0], (sy - AT[1]) * CROP[1]) / math.hypot(*CROP))
            inside.append(0.0 <= sx <= 1.0 and 0.0 <= sy <= 1.0)
            if inside[-1]:
                jitter = rng.normal(0.0, noise_px, size=4) * (1.0, 1.0, 1.0, 2.0)
                box = (x - x0 + jitter[0], y - y0 + jitter[1], w + jitter[2], h + jitter[3])
                actors["person"] = ActorObservation("person", box)
        telemetry = Telemetry(t, (0.0, pitch, yaw), (0.0, pitch, yaw))
        out = controller.update(t, request, FrameObservation(t, CROP, actors), telemetry)
        angles.append((yaw, pitch))
        yaw += out.speed.yaw_dps / FPS
        pitch += out.speed.pitch_dps / FPS
    jerk = np.diff(np.array(angles), n=3, axis=0) * FPS**3
    return {
        "jerk_rms": float(np.sqrt((jerk**2).sum(axis=1).mean())),
        "in_frame": float(np.mean(inside)),
        "p95": float(np.percentile(errors, 95)),
    }


@pytest.mark.data
@pytest.mark.parametrize("noise_px", [2.0, 3.0])
def test_full_control_on_real_motion_meets_the_sim_targets(tracking_root: Path, noise_px: float) -> None:
    rows = _rows(tracking_root)
    full = _replay(rows, "none", noise_px)
    standard = _replay(rows, "standard", noise_px)
    assert full["in_frame"] >= 0.98
    assert full["jerk_rms"] <= 0.2 * standard["jerk_rms"]
    # Ground truth never flickers, so standard control re-centres at once after the 35-frame occlusion
    # while the full controller ramps the re-acquired actor in over appear_s (1 s) and low-passes its
    # framing speed over 0.5 s: that sets this p95 (3.0x; 1.7x before the low-pass, which real tracks
    # need: docs/benchmarks.md). With the real tracker (lookout sim) the full controller's p95 is 1.02x.
    assert full["p95"] <= 3.3 * standard["p95"]
