"""`lookout sim` keeps what it wrote when stopped: Ctrl-C ends it early with every file written and
metrics for the frames done; kill -9 leaves telemetry, frames and a playable video up to the last frame."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import pytest

from lookout.recording import read_jsonl
from lookout.settings import REPO_ROOT
from tests.integration.test_sim_closed_loop import OFF_CENTRE

pytestmark = [pytest.mark.data, pytest.mark.slow]
LIMIT = 200
TICKS_PER_FRAME = 8  # 80 Hz gimbal ticks at the sequence's 10 fps


@pytest.fixture
def sim(tracking_root: Path, tmp_path: Path) -> Iterator[tuple[subprocess.Popen[bytes], Path]]:
    script = tmp_path / "script.json"
    script.write_text(json.dumps(OFF_CENTRE))
    out = tmp_path / "out"
    sequence = tracking_root / "uav123_10fps" / "group3_2"
    command = [
        sys.executable, "-m", "lookout", "sim", "--sequence", str(sequence),
        "--script", str(script), "--out", str(out), "--limit", str(LIMIT),
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    yield proc, out
    if proc.poll() is None:
        proc.kill()
        proc.wait()


def _wait_for_frames(proc: subprocess.Popen[bytes], out: Path, count: int) -> None:
    """Poll the frame log until it holds `count` lines (the run is under way)."""
    path = out / "frames.jsonl"
    for _ in range(6000):
        if path.exists() and path.read_text().count("\n") >= count:
            return
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        time.sleep(0.05)
    pytest.fail(f"no {count} frames written within 300 s")


def _video_frames(path: Path) -> int:
    capture = cv2.VideoCapture(str(path))
    assert capture.isOpened(), path
    count = 0
    while capture.read()[0]:
        count += 1
    capture.release()
    return count


def test_ctrl_c_stops_the_run_early_and_keeps_every_output(sim: tuple[subprocess.Popen[bytes], Path]) -> None:
    proc, out = sim
    _wait_for_frames(proc, out, 10)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130  # interrupted, not run to the end
    frames = list(read_jsonl(out / "frames.jsonl"))
    assert 10 <= len(frames) < LIMIT
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["state"] == "interrupted"
    assert metrics["frames"] == len(frames)
    ticks = len(list(read_jsonl(out / "telemetry.jsonl")))
    assert TICKS_PER_FRAME * (len(frames) - 1) <= ticks <= TICKS_PER_FRAME * len(frames)  # the last frame's
    # gimbal period may not have run: Ctrl-C lands where the stepped gimbal yields, before its ticks
    assert _video_frames(out / "annotated.mjpeg") == len(frames)


def test_kill_9_leaves_telemetry_frames_metrics_and_a_playable_video(
    sim: tuple[subprocess.Popen[bytes], Path],
) -> None:
    proc, out = sim
    _wait_for_frames(proc, out, 55)  # past the first periodic metrics.json (every 50 frames)
    proc.kill()
    proc.wait()
    frames = list(read_jsonl(out / "frames.jsonl"))  # a torn last line is dropped
    assert len(frames) >= 55
    assert len(list(read_jsonl(out / "telemetry.jsonl"))) >= TICKS_PER_FRAME * (len(frames) - 1)
    metrics = json.loads((out / "metrics.json").read_text())  # whole: written atomically
    assert metrics["state"] == "running"
    assert metrics["frames"] >= 50
    assert _video_frames(out / "annotated.mjpeg") >= len(frames) - 1
