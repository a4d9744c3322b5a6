"""`lookout bench pipeline` on real footage: its speed run reports every stage and keeps the detector
within its pixel budget (no speed is asserted: speed belongs to docs/benchmarks.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main

BUDGET = 170_000
FULL_PASS = 416 * 256
"""A 640x360 frame's full-frame pass."""


@pytest.mark.slow
@pytest.mark.data
def test_speed_run_reports_its_stages_and_stays_within_the_budget(
    tracking_root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames = 30
    argv = ["bench", "pipeline", "--json", "--no-recall", "--frames", str(frames), "--budget", str(BUDGET)]
    assert main([*argv, "--data", str(tracking_root)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["actors"] == 3
    assert out["frames"] == frames
    assert out["frame_size"] == [640, 360]
    for stage in ("fps", "fps_sync", "detect_ms", "embed_ms", "associate_ms", "associate_20_ms"):
        assert out[stage] > 0, stage
    assert 0 < out["full_frame_share"] <= 1
    # the budget may spend at most one saved-up full pass beyond its average
    assert out["detector_pixels_mean"] <= BUDGET + FULL_PASS / frames
