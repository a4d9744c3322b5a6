"""Acceptance of the closed-loop simulator (issue 6): full versus standard control on UAV123 group3_2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.settings import REPO_ROOT

SCRIPT = REPO_ROOT / "examples" / "sim-frame-person.json"


@pytest.mark.slow
def test_full_controller_frames_smoother_than_standard(tracking_root: Path, tmp_path: Path) -> None:
    """640x360 guide crop, frame behavior on the annotated person; the full run and the standard ablation."""
    out = tmp_path / "out"
    code = main(
        [
            "sim",
            "--sequence",
            str(tracking_root / "uav123_10fps" / "group3_2"),
            "--script",
            str(SCRIPT),
            "--out",
            str(out),
            "--crop",
            "640x360",
            "--compare",
            "--no-video",
        ]
    )
    assert code == 0
    full = json.loads((out / "metrics.json").read_text())
    standard = json.loads((out / "standard" / "metrics.json").read_text())
    assert full["controller"] == "full"
    assert standard["controller"] == "standard"
    # both cameras really followed someone (a tracker that loses everyone would pass the ratios vacuously)
    assert full["camera"]["speed_rms_dps"] > 0.5
    assert standard["camera"]["speed_rms_dps"] > 0.5
    f, s = full["actors"]["person"], standard["actors"]["person"]
    assert f["visible_frames"] == s["visible_frames"] == 421 - 47
    assert f["in_frame_ratio"] >= 0.98
    assert full["camera"]["jerk_rms_dps3"] <= 0.2 * standard["camera"]["jerk_rms_dps3"]
    assert f["framing_error_p95"] <= 1.5 * s["framing_error_p95"]
    # at the 80 Hz gimbal ticks (the emulated camera's exact angles), where the control law now runs too
    assert full["camera_ticks"]["jerk_rms_dps3"] <= 0.3 * standard["camera_ticks"]["jerk_rms_dps3"]
