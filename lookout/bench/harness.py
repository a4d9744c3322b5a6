"""Run one tracker over one actor of one recorded sequence and score every frame after the first."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import cv2
import numpy as np

from lookout.bench.cache import FrameInputs, Recording
from lookout.bench.metrics import FrameScore, score_frame
from lookout.bench.peers.base import Answer, PeerTracker, best_fit
from lookout.bench.sequences import Sequence
from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame

FrameSource = Callable[[int], Frame]


@dataclass(frozen=True, slots=True)
class ActorRun:
    """One tracker's answers for one actor: per scored frame (frames 1..n-1) answer, score and T."""

    sequence: str
    actor: str
    tracker: str
    seed: int
    start_box: Box
    answers: tuple[Answer | None, ...]
    scores: tuple[FrameScore, ...]
    t_ms: tuple[float, ...]


def image_source(sequence: Sequence) -> FrameSource:
    """Reads frame i of `sequence` from disk."""

    def read(i: int) -> Frame:
        image = cv2.imread(str(sequence.frames[i]), cv2.IMREAD_COLOR)
        if image is None:
            raise DataError(f"{sequence.frames[i]}: cannot read image")
        return np.asarray(image, dtype=np.uint8)

    return read


def blank_source(sequence: Sequence) -> FrameSource:
    """A black frame of the sequence's size for trackers that never look at pixels."""
    w, h = sequence.frame_size
    blank: Frame = np.broadcast_to(np.zeros((1, 1, 3), np.uint8), (h, w, 3))
    return lambda i: blank


def start_box(tracker: PeerTracker, recording: Recording, truth0: Box) -> Box:
    """Detection-based trackers start from the detection best fitting the first box, others from it."""
    if not tracker.uses_detections:
        return truth0
    detections = recording.frames[0].detections
    index = best_fit(detections, truth0)
    if index is None:
        raise DataError(f"{recording.sequence}: no detection overlaps the first ground-truth box {truth0}")
    return detections[index].box


def _enrolled(detections: tuple[Detection, ...], box: Box) -> tuple[Detection, ...]:
    """The first frame's detections with the enrollment detection at full confidence, as an operator
    picking it would: peers whose score thresholds would not start a track from it start one."""
    return tuple(replace(d, score=1.0) if d.box == box else d for d in detections)


def run_actor(
    tracker: PeerTracker,
    sequence: Sequence,
    actor: str,
    recording: Recording,
    frames: FrameSource,
    seed: int = 0,
) -> ActorRun:
    """Start `tracker` on the actor's first box and step it through the rest of the sequence.

    T per frame is the tracker's own step time plus, for detection-based trackers, the recorded
    detection time and the embedding time of the detections it used (all of them, or only those
    LookOut embedded lazily).
    """
    truth = sequence.actors[actor]
    if len(recording) != len(sequence):
        raise DataError(f"{sequence.name}: recording has {len(recording)} frames, sequence {len(sequence)}")
    first = truth[0]
    if first is None:
        raise DataError(f"{sequence.name}: actor {actor} is hidden in the first frame")
    box = start_box(tracker, recording, first)
    inputs = recording.frames[0]
    tracker.start(frames(0), box, _enrolled(inputs.detections, box), inputs.embeddings, sequence.time(0))
    answers: list[Answer | None] = []
    scores: list[FrameScore] = []
    t_ms: list[float] = []
    for i in range(1, len(sequence)):
        inputs = recording.frames[i]
        frame = frames(i)
        t0 = time.perf_counter()
        answer = tracker.step(frame, inputs.detections, inputs.embeddings, sequence.time(i))
        step_ms = (time.perf_counter() - t0) * 1e3
        answers.append(answer)
        scores.append(score_frame(answer.box if answer else None, truth[i], sequence.frame_size))
        t_ms.append(step_ms + _perception_ms(tracker, inputs))
    return ActorRun(sequence.name, actor, tracker.name, seed, box, tuple(answers), tuple(scores), tuple(t_ms))


def _perception_ms(tracker: PeerTracker, inputs: FrameInputs) -> float:
    if not tracker.uses_detections:
        return 0.0
    if not tracker.uses_embeddings:
        return inputs.detect_ms
    embedded = getattr(tracker, "embedded_last_update", None)
    count = len(inputs.detections) if embedded is None else int(embedded)
    return inputs.detect_ms + inputs.embed_ms_per_detection * count
