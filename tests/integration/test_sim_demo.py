"""`lookout demo` end to end: vtest.avi from opencv-doc, the gimbal emulator on a pty, the real driver."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from lookout.cli import main


@pytest.mark.slow
def test_demo_runs_the_loop_over_a_pty(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if shutil.which("apt-get") is None or shutil.which("dpkg-deb") is None:
        pytest.skip("the demo footage comes from Debian's opencv-doc package (needs apt-get and dpkg-deb)")
    out = tmp_path / "demo"
    assert main(["demo", "--limit", "60", "--out", str(out), "--no-video"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["gimbal"] == "pty"
    assert metrics["frames"] >= 1
    ticks = [json.loads(line) for line in (out / "telemetry.jsonl").read_text().splitlines()]
    assert len(ticks) >= 100  # about 50 Hz of telemetry for 6 s, through the driver
    frames = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert any(f["actors"] for f in frames)  # the first walker was enrolled
    assert (out / "speed_traces.png").is_file()
