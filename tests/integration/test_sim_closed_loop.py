"""Closed loop on real footage: `lookout sim` with the real tracker, runner, controller, emulated gimbal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main

OFF_CENTRE = {
    "lookout_script_version": 1,
    "name": "frame-left",
    "actors": [{"id": "person", "kind": "person"}],
    "commands": {
        "automatic": "lookout go",
        "manual": "lookout stop",
        "next": "lookout next",
        "restart": "lookout again",
    },
    "scripts": [
        {
            "id": "main",
            "call_phrase": "lookout main",
            "steps": [
                {
                    "behavior": {
                        "type": "frame",
                        "transition_s": 1.0,
                        "targets": [{"actor": "person", "at": [0.3, 0.45], "leniency": [0.05, 0.05]}],
                    }
                }
            ],
        }
    ],
}


@pytest.mark.slow
def test_camera_turns_to_put_the_person_left(tracking_root: Path, tmp_path: Path) -> None:
    """group3_2's first 8 s: the crop starts centred on the person; the script wants them at x = 0.3."""
    script = tmp_path / "frame-left.json"
    script.write_text(json.dumps(OFF_CENTRE))
    out = tmp_path / "out"
    code = main(
        [
            "sim",
            "--sequence",
            str(tracking_root / "uav123_10fps" / "group3_2"),
            "--script",
            str(script),
            "--out",
            str(out),
            "--limit",
            "80",
        ]
    )
    assert code == 0
    person = json.loads((out / "metrics.json").read_text())["actors"]["person"]
    assert person["visible_frames"] == 80
    assert person["in_frame_ratio"] == 1.0
    frames = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert len(frames) == 80
    # to put the person at 0.3 of a 640 px crop the camera turns right by about 0.2 x 640 px
    assert frames[-1]["crop"][0] - frames[0]["crop"][0] > 60
    late = [f for f in frames[40:] if f["truth"] is not None]
    xs = [(f["truth"][0] + f["truth"][2] / 2) / 640 for f in late]
    assert abs(sum(xs) / len(xs) - 0.3) < 0.1
    assert len((out / "telemetry.jsonl").read_text().splitlines()) == 80 * 8
    for name in ("annotated.mjpeg", "speed_traces.png", "leniency_curves.png"):
        assert (out / name).stat().st_size > 0
