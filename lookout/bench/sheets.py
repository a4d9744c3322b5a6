"""Contact sheets of a tracker's worst failure windows: ground truth, its answer and the detections."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from lookout.bench.cache import Recording
from lookout.bench.harness import ActorRun, image_source
from lookout.bench.report import Window
from lookout.bench.sequences import Sequence as BenchSequence
from lookout.observations import Box
from lookout.vision.base import Frame

THUMB_HEIGHT = 180
PER_ROW = 6
"""Thumbnails per window: frames spread from just before the window to just after it."""
CONTEXT = 2
GREEN, RED, GREY, YELLOW = (60, 200, 60), (40, 40, 230), (170, 170, 170), (0, 215, 255)


def write_sheet(
    path: Path,
    sequence: BenchSequence,
    recording: Recording,
    run: ActorRun,
    windows: Sequence[Window],
) -> Path:
    """One PNG, a row per window: green truth, red answer, grey detections, yellow ROI passes."""
    read = image_source(sequence)
    truth = sequence.actors[run.actor]
    rows: list[Frame] = []
    for window in windows:
        lo = max(1, window.start - CONTEXT)
        hi = min(len(sequence) - 1, window.end + CONTEXT)
        picks = sorted({round(v) for v in np.linspace(lo, hi, PER_ROW)})
        thumbs = [_thumb(read(i), i, truth[i], run, recording, sequence.frame_size) for i in picks]
        thumbs += [np.zeros_like(thumbs[0])] * (PER_ROW - len(thumbs))
        rows.append(np.hstack(thumbs))
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.vstack(rows) if rows else np.zeros((THUMB_HEIGHT, THUMB_HEIGHT, 3), np.uint8))
    return path


def _thumb(
    frame: Frame,
    i: int,
    truth: Box | None,
    run: ActorRun,
    recording: Recording,
    frame_size: tuple[int, int],
) -> Frame:
    image = frame.copy()
    for roi in recording.frames[i].rois:
        _rect(image, roi, YELLOW, 1)
    for det in recording.frames[i].detections:
        _rect(image, det.box, GREY, 1)
    if truth is not None:
        _rect(image, truth, GREEN, 2)
    answer = run.answers[i - 1]
    if answer is not None:
        _rect(image, answer.box, RED, 2)
    scale = THUMB_HEIGHT / frame_size[1]
    small = cv2.resize(image, (max(1, round(frame_size[0] * scale)), THUMB_HEIGHT))
    label = f"{i} {run.scores[i - 1].outcome}"
    cv2.putText(small, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(small, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return small  # type: ignore[return-value]


def _rect(image: Frame, box: Box, colour: tuple[int, int, int], thickness: int) -> None:
    x, y, w, h = box
    cv2.rectangle(image, (round(x), round(y)), (round(x + w), round(y + h)), colour, thickness)
