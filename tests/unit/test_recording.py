"""The crash-safe writers: JSON lines readable while written, atomic JSON, an MJPEG stream a kill leaves
playable."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.errors import DataError
from lookout.recording import JsonlWriter, MjpegWriter, jsonable, read_jsonl, read_mjpeg, write_json_atomic
from lookout.settings import REPO_ROOT


def test_each_jsonl_line_is_on_disk_as_soon_as_it_is_written(tmp_path: Path) -> None:
    writer = JsonlWriter(tmp_path / "x.jsonl")
    writer.write({"t": 0.1, "box": (1.0, 2.0, 3.0, 4.0)})
    writer.write({"t": 0.2, "value": np.float64(1.5), "nan": float("nan")})
    lines = (tmp_path / "x.jsonl").read_text().splitlines()  # still open
    assert [json.loads(line) for line in lines] == [
        {"t": 0.1, "box": [1.0, 2.0, 3.0, 4.0]},
        {"t": 0.2, "value": 1.5, "nan": None},
    ]
    writer.close()
    with pytest.raises(DataError, match="after close"):
        writer.write({})


def test_reading_skips_a_torn_last_line_and_names_a_bad_middle_one(tmp_path: Path) -> None:
    path = tmp_path / "x.jsonl"
    path.write_text('{"a": 1}\n{"a": 2}\n{"a": 3, "b"')
    assert list(read_jsonl(path)) == [{"a": 1}, {"a": 2}]
    path.write_text('{"a": 1}\nnot json\n{"a": 3}\n')
    with pytest.raises(DataError, match=r"x\.jsonl:2"):
        list(read_jsonl(path))


def test_floats_survive_a_round_trip_exactly(tmp_path: Path) -> None:
    values = [0.1 + 0.2, 1 / 3, 679.124874504, -12.4365234375, 5e-324]
    with JsonlWriter(tmp_path / "x.jsonl") as writer:
        writer.write({"v": values})
    assert next(read_jsonl(tmp_path / "x.jsonl"))["v"] == values


def test_atomic_json_keeps_the_old_file_when_writing_fails(tmp_path: Path) -> None:
    path = tmp_path / "metrics.json"
    write_json_atomic(path, {"frames": 1})
    assert oct(path.stat().st_mode & 0o777) == oct(0o644)

    class Unwritable:
        def __str__(self) -> str:
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_json_atomic(path, {"frames": Unwritable()})
    assert json.loads(path.read_text()) == {"frames": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]  # no temporary left


def test_jsonable_handles_dataclasses_models_and_paths() -> None:
    from lookout.gimbal.interface import SpeedCommand
    from lookout.runtime.events import OperatorEvent

    assert jsonable(SpeedCommand(1.0, 2.0)) == {"yaw_dps": 1.0, "pitch_dps": 2.0, "roll_dps": 0.0}
    assert jsonable(OperatorEvent(t=1.0, text="hi"))["text"] == "hi"
    assert jsonable({"p": Path("a/b"), 3: (1, 2)}) == {"p": "a/b", "3": [1, 2]}


WRITER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    import numpy as np
    from lookout.recording import MjpegWriter
    writer = MjpegWriter(Path(sys.argv[1]))
    for i in range(100000):
        image = np.zeros((120, 160, 3), np.uint8)
        image[:, : (i * 7) % 160] = (0, 0, 255)
        writer.write(image)
        print(i + 1, flush=True)
        time.sleep(0.01)
    """
)


def test_an_mjpeg_stream_killed_mid_write_plays_up_to_its_last_frame(tmp_path: Path) -> None:
    path = tmp_path / "video.mjpeg"
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    command = [sys.executable, "-c", WRITER, str(path)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None
    written = 0
    for line in proc.stdout:
        written = int(line)
        if written >= 30:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    capture = cv2.VideoCapture(str(path))
    assert capture.isOpened()
    count = 0
    while capture.read()[0]:
        count += 1
    capture.release()
    assert count >= written  # every frame reported written is in the file, playable
    frames = list(read_mjpeg(path))
    assert len(frames) == count
    assert frames[0].shape == (120, 160, 3)


def test_mjpeg_frames_read_back_close_to_what_was_written(tmp_path: Path) -> None:
    image = np.zeros((90, 120, 3), np.uint8)
    image[20:70, 30:90] = (200, 60, 30)
    with MjpegWriter(tmp_path / "v.mjpeg", quality=95) as writer:
        for _ in range(3):
            writer.write(image)
    frames = list(read_mjpeg(tmp_path / "v.mjpeg"))
    assert len(frames) == 3
    assert np.abs(frames[2].astype(int) - image.astype(int)).mean() < 3.0
