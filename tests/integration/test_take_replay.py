"""A take written by `lookout run` over replayed footage and the gimbal emulator on a pty, read back and
replayed by `lookout replay`: with nothing changed the commands come back exactly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.recording import read_mjpeg
from lookout.runtime.take import TAKE_FILES
from tests.integration.test_daemon_live import RIGHT_OF_THE_WALKER

pytestmark = [pytest.mark.data, pytest.mark.slow]

TWO_STEPS = {
    **RIGHT_OF_THE_WALKER,
    "scripts": [{"id": "main", "steps": [
        {**RIGHT_OF_THE_WALKER["scripts"][0]["steps"][0], "until": {"type": "elapsed", "seconds": 1.5}},
        {"behavior": {"type": "frame", "transition_s": 0.5,
                      "targets": [{"actor": "walker", "at": [0.4, 0.45], "leniency": [0.05, 0.05]}]}},
    ]}],
}  # fmt: skip


@pytest.fixture(scope="module")
def take(tracking_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    work = tmp_path_factory.mktemp("take")
    script = work / "script.json"
    script.write_text(json.dumps(TWO_STEPS))
    folder = work / "take"
    code = main([
        "run", "--script", str(script), "--frames", str(tracking_root / "otb" / "Skating1" / "img"),
        "--fps", "4", "--emulate", "--enroll", "walker=161,187,34,84", "--automatic", "--no-speech",
        "--duration", "12", "--take", str(folder),
    ])  # fmt: skip
    assert code == 0
    return folder


def test_the_take_has_every_file_and_each_line_parses(take: Path) -> None:
    for name in (*TAKE_FILES, "guide.mjpeg"):
        assert (take / name).stat().st_size > 0, name
    info = json.loads((take / "take.json").read_text())
    assert info["script"]["name"] == "frame-right"
    assert info["end_reason"]
    parsed = {n: [json.loads(x) for x in (take / n).read_text().splitlines()] for n in TAKE_FILES[1:]}
    frames = [r for r in parsed["frames.jsonl"] if r["type"] == "frame"]
    assert len(frames) == info["frames"] > 5
    assert len(parsed["telemetry.jsonl"]) == info["telemetry_samples"] > 50  # the driver's 50 Hz stream
    assert any("enrolled" in e["text"] for e in parsed["events.jsonl"])
    assert {f["runner"]["mode"] for f in frames} >= {"automatic"}
    assert sum(1 for _ in read_mjpeg(take / "guide.mjpeg")) == len(frames)


def test_replay_reproduces_the_commands_and_a_change_shows(take: Path, tmp_path: Path) -> None:
    same = tmp_path / "same"
    assert main(["replay", str(take), "--out", str(same)]) == 0
    metrics = json.loads((same / "metrics.json").read_text())
    assert metrics["frames"] > 5
    assert metrics["max_command_diff_dps"] < 1e-6
    frames = [json.loads(x) for x in (take / "frames.jsonl").read_text().splitlines()]
    framed = [
        f for f in frames if f.get("type") == "frame" and f["controller"]["weights"].get("walker", 0) > 0
    ]
    assert len(framed) > 1, "the walker was hardly framed (the tracker lost it: machine overloaded?)"
    changed = tmp_path / "changed"
    assert main(["replay", str(take), "--set", "control.eta_x=0.1", "--out", str(changed)]) == 0
    metrics = json.loads((changed / "metrics.json").read_text())
    assert metrics["max_command_diff_dps"] > 1e-3
    for name in ("commands.png", "framing.png"):
        assert (changed / name).stat().st_size > 10_000
    rows = [json.loads(x) for x in (changed / "replay.jsonl").read_text().splitlines()]
    assert len(rows) == metrics["frames"]


def test_retrack_runs_the_tracker_over_the_guide_video(take: Path, tmp_path: Path) -> None:
    assert main(["replay", str(take), "--retrack", "--out", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    frames = [json.loads(x) for x in (take / "frames.jsonl").read_text().splitlines()]
    assert metrics["frames"] == sum(f["type"] == "frame" for f in frames)
    assert metrics["retrack"] is True
    assert (tmp_path / "commands.png").stat().st_size > 10_000
