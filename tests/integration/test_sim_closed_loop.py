"""Closed loop on real footage: `lookout sim` with the real tracker, runner, controller, emulated gimbal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.settings import REPO_ROOT

SCRIPT = REPO_ROOT / "examples" / "sim-frame-person.json"


@pytest.mark.slow
def test_subway_walker_stays_framed(tracking_root: Path, tmp_path: Path) -> None:
    """A small walker crosses the Subway world; the 240x180 guide crop has to pan to keep them framed."""
    out = tmp_path / "out"
    code = main([
        "sim", "--sequence", str(tracking_root / "otb" / "Subway"), "--script", str(SCRIPT),
        "--out", str(out), "--crop", "240x180", "--world-hfov", "70",
    ])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    person = metrics["actors"]["person"]
    assert person["visible_frames"] == 175
    assert person["in_frame_ratio"] >= 0.95
    assert person["framing_error_mean"] < 0.15
    # the walker crosses most of the world: the camera must have turned right to follow
    frames = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert frames[-1]["crop"][0] - frames[0]["crop"][0] > 50
    ticks = (out / "telemetry.jsonl").read_text().splitlines()
    assert len(ticks) >= 175 * 2
    for name in ("annotated.avi", "speed_traces.png", "leniency_curves.png"):
        assert (out / name).stat().st_size > 0
