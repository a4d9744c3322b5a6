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
    # the floor (one fp32 416 x 416 pass) is timed in the same run, and the frame is measured against it
    assert out["floor_ms"] > 0
    assert out["frame_ms"] == pytest.approx(1e3 / out["fps"], rel=0.01)
    assert out["frame_ratio"] == pytest.approx(out["frame_ms"] / out["floor_ms"], rel=0.01)
    assert out["floor_range_ms"][0] <= out["floor_ms"] <= out["floor_range_ms"][1]
    assert out["precision"] == "fp32"
    # the budget may spend at most one saved-up full pass beyond its average
    assert out["detector_pixels_mean"] <= BUDGET + FULL_PASS / frames
    assert out["overlap"] is True
    assert out["floor_threads"] == out["threads"]


@pytest.mark.slow
@pytest.mark.data
def test_speed_switches_without_overlap_or_the_one_after_the_other_run(
    tracking_root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bench", "pipeline", "--json", "--no-recall", "--frames", "5", "--actors", "1"]
    switches = ["--no-sync", "--no-overlap", "--threads", "1", "--floor-threads", "2", "--precision", "mixed"]
    assert main([*argv, *switches, "--data", str(tracking_root)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["overlap"], out["threads"], out["floor_threads"], out["precision"]) == (False, 1, 2, "mixed")
    assert out["frames"] == 5
    assert out["frame_ratio"] == pytest.approx(out["frame_ms"] / out["floor_ms"], rel=0.01)
    assert "frame_sync_ms" not in out  # no one-after-the-other run
    assert "embedded_mean" not in out
