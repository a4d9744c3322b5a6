"""The OpenCV single-object peers run, after scripts/bootstrap, on real frames of the shared footage."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lookout.bench import peers
from lookout.bench.harness import image_source
from lookout.bench.metrics import iou
from lookout.bench.peers import opencv
from lookout.bench.sequences import load

SEQUENCE = "otb/Woman"
FRAMES = 20


@pytest.mark.data
@pytest.mark.parametrize("kind", opencv.NAMES)
def test_each_opencv_peer_runs_on_real_frames(tracking_root: Path, kind: str) -> None:
    name = f"opencv-{kind}"
    why = peers.unavailable(name)
    if why:
        pytest.fail(f"{name} should run after scripts/bootstrap: {why}")
    sequence = load(tracking_root / SEQUENCE, tracking_root)
    truth = sequence.actors[next(iter(sequence.actors))]
    first = truth[0]
    assert first is not None
    read = image_source(sequence)
    tracker = peers.make(name)
    none = np.zeros((0, 3), np.float32)
    tracker.start(read(0), first, [], none, sequence.time(0))
    overlaps = []
    for i in range(1, FRAMES + 1):
        answer = tracker.step(read(i), [], none, sequence.time(i))
        box = truth[i]
        overlaps.append(iou(answer.box, box) if answer is not None and box is not None else 0.0)
    assert any(o > 0 for o in overlaps), f"{name} never gave a box on the walker"
    if kind in ("csrt", "kcf", "mil"):
        assert sum(o >= 0.5 for o in overlaps) >= FRAMES // 2, f"{name} lost the walker: {overlaps}"
