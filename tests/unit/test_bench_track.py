"""The benchmark loop on a synthetic sequence with a scripted detector: scores, JSON shape, cache."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import pytest
from rich.console import Console

from lookout.bench.record import Perception
from lookout.bench.sequences import load_all
from lookout.bench.track import benchmark
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

FRAMES = 30
HIDDEN = range(12, 16)
W, H = 120, 80


def _target(i: int) -> Box:
    return (10.0 + 2 * i, 20.0, 12.0, 30.0)


DISTRACTOR: Box = (90.0, 30.0, 12.0, 30.0)


def _write_sequence(root: Path) -> None:
    folder = root / "synthetic" / "Walk"
    (folder / "img").mkdir(parents=True)
    rows = ["frame,file,x,y,w,h,present,clipped\n"]
    for i in range(FRAMES):
        image = np.zeros((H, W, 3), np.uint8)
        image[0, 0] = i  # the scripted detector reads the frame number here
        x, y, w, h = (int(v) for v in DISTRACTOR)
        image[y : y + h, x : x + w] = (0, 0, 255)
        present = i not in HIDDEN
        if present:
            x, y, w, h = (int(v) for v in _target(i))
            image[y : y + h, x : x + w] = (255, 0, 0)
        cv2.imwrite(str(folder / "img" / f"{i + 1:04d}.png"), image)
        tx, ty, tw, th = _target(i)
        rows.append(
            f"{i + 1},img/{i + 1:04d}.png,{tx + 1},{ty + 1},{tw},{th},1,0\n"
            if present
            else f"{i + 1},img/{i + 1:04d}.png,,,,,0,0\n"
        )
    (folder / "annotations.csv").write_text("".join(rows))


class _Detector:
    calls = 0

    def detect(self, frame: Frame, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        _Detector.calls += 1
        i = int(frame[0, 0, 0])
        out = [Detection(DISTRACTOR, 0.9)]
        if i not in HIDDEN:
            out.append(Detection(_target(i), 0.8))
        return out


class _MeanColour:
    dim = 3

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> np.ndarray:
        rows = []
        for x, y, w, h in boxes:
            crop = frame[int(y) + 1 : int(y + h) - 1, int(x) + 1 : int(x + w) - 1].reshape(-1, 3)
            mean = crop.mean(axis=0) + 1e-3
            rows.append(mean / np.linalg.norm(mean))
        return np.asarray(rows, np.float32).reshape(-1, 3)


def test_benchmark_scores_lookout_and_peers_and_reuses_the_recording(tmp_path: Path) -> None:
    _write_sequence(tmp_path / "data")
    sequences = load_all(tmp_path / "data")
    perception = ({"fake": 1}, lambda: Perception(_Detector(), _MeanColour()))
    console = Console(file=None, quiet=True)
    result, runs, recordings = benchmark(
        sequences,
        ["lookout", "lookout-paper", "sort", "opencv-mil"],
        2,
        perception,
        tmp_path / "cache",
        "lookout",
        console,
        embedder="histogram",
    )
    assert set(result["summary"]) == {"lookout", "lookout-paper", "sort", "opencv-mil"}
    scored = FRAMES - 1
    for name, row in result["sequences"]["synthetic/Walk"].items():
        assert row["frames"] == scored, name
        assert row["TP"] + row["MT"] + row["FP"] == pytest.approx(scored), name
    lookout = result["summary"]["lookout"]
    assert lookout["runs"] == 2
    assert result["summary"]["sort"]["runs"] == 1
    # Both follow the target through the short gap: hidden frames count as TP when the tracker gives
    # nothing (LookOut coasts into the gap on its prediction, but answers only with detector boxes).
    paper = result["summary"]["lookout-paper"]
    for row in (paper, lookout):
        assert row["TP"] >= 0.85
        assert row["FP"] == 0.0
    assert 0.0 < lookout["F"] <= 1.0
    assert len(runs) == 2 + 2 + 1 + 1
    assert len(recordings["synthetic/Walk"]) == FRAMES
    assert (tmp_path / "cache" / "bench").is_dir()

    calls = _Detector.calls

    def no_detector() -> Perception:
        raise AssertionError("the cached recording should have been used")

    again, _, _ = benchmark(
        sequences,
        ["lookout"],
        2,
        ({"fake": 1}, no_detector),
        tmp_path / "cache",
        "lookout",
        console,
        embedder="histogram",
    )
    assert again["summary"]["lookout"]["TP"] == lookout["TP"]
    assert _Detector.calls == calls
