"""Record a sequence's perception inputs once, with LookOut's region-of-interest passes in the loop.

The detection set of frame i is a full-frame pass plus one closer pass per region of interest that
LookOut's full tracker (seed 0) asked for after frame i - 1; the ground truth never places a region.
Every tracker then replays the same per-frame detections and encodings, so all see identical inputs.
Frame 0 (enrollment) gets a closer pass around the actor's first box, as LookOut's enrollment does;
if still no detection fits that box (IoU >= 0.3, LookOut's enrollment rule), the box itself is added
to frame 0 as a detection (the operator's enrollment box), so that every detection-based tracker
can start from it.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

import lookout.tracking
import lookout.vision
from lookout.bench import cache
from lookout.bench.cache import FrameInputs, Recording
from lookout.bench.harness import image_source
from lookout.bench.peers.lookout import DEFAULT_EMBEDDER, LookOutTracker
from lookout.bench.sequences import Sequence as BenchSequence
from lookout.observations import Detection
from lookout.tracking.enrollment import select_enrollment
from lookout.tracking.pipeline import DetectionPlan, RoiDetector, TrackingPipeline
from lookout.vision.base import Embedder
from lookout.vision.roi import square_around

RoiMode = Literal["lookout", "none"]
ENROLLMENT_SCORE = 1.0


@dataclass(frozen=True)
class Perception:
    """The detector and embedder of a benchmark run."""

    detector: RoiDetector
    embedder: Embedder


def tracking_digest() -> str:
    """sha256 over LookOut's tracker sources (and the vision parts it uses to place and follow regions):
    a recording with ROI passes depends on them."""
    digest = hashlib.sha256()
    vision = Path(lookout.vision.__file__).parent
    for path in [
        *sorted(Path(lookout.tracking.__file__).parent.glob("*.py")),
        vision / "roi.py",
        vision / "template.py",
    ]:
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def recording_key(sequence: BenchSequence, identity: dict[str, object], roi: RoiMode) -> str:
    """The cache key of a sequence's recording under perception `identity` (model digests, config); the
    frame rate is part of it, as the guiding tracker's ROI passes follow the frame times."""
    first_boxes = {a: t[0] for a, t in sequence.actors.items()}
    parts: dict[str, object] = {
        "format": cache.FORMAT_VERSION,
        "footage": str(sequence.frames[0].resolve()),
        "frames": len(sequence),
        "fps": sequence.fps,
        "first_boxes": first_boxes,
        "perception": identity,
        "roi": roi,
    }
    if roi == "lookout" and sequence.kind == "single":
        parts["tracker"] = tracking_digest()
    return cache.cache_key(parts)


def load_or_record(
    sequence: BenchSequence,
    perception: Callable[[], Perception],
    identity: dict[str, object],
    cache_dir: Path,
    roi: RoiMode,
    on_frame: Callable[[], None] | None = None,
    embedder: str = DEFAULT_EMBEDDER,
) -> tuple[Recording, bool]:
    """The cached recording of `sequence` when there is one, else a new one (saved); True if new.

    `embedder` is the kind of the perception's embedder (the guiding tracker's gates follow it)."""
    key = recording_key(sequence, identity, roi)
    path = cache.cache_path(cache_dir, sequence.name, key)
    if path.is_file():
        return cache.load(path), False
    recording = record(sequence, perception(), roi, on_frame, embedder)
    cache.save(recording, path)
    return recording, True


def record(
    sequence: BenchSequence,
    perception: Perception,
    roi: RoiMode,
    on_frame: Callable[[], None] | None = None,
    embedder: str = DEFAULT_EMBEDDER,
) -> Recording:
    """Run perception over every frame; ROI passes follow LookOut's full tracker on single-target
    sequences when `roi` is "lookout" (multi-person sequences get full-frame passes only)."""
    read = image_source(sequence)
    guided = roi == "lookout" and sequence.kind == "single"
    guide = LookOutTracker("full", seed=0, embedder=embedder)
    pipeline = TrackingPipeline(perception.detector, perception.embedder, guide.tracker, use_rois=guided)
    cfg = guide.config
    size = sequence.frame_size
    truth = next(iter(sequence.actors.values()))
    first = truth[0]
    assert first is not None
    frames: list[FrameInputs] = []
    for i in range(len(sequence)):
        frame = read(i)
        if i == 0:
            # the enrollment frame: a closer pass around the operator's box, as TrackingPipeline.enroll does
            plan = DetectionPlan((square_around(first, size, cfg.roi_scale),) if guided else (), True)
        else:
            plan = pipeline.plan(size)
        t0 = time.perf_counter()
        detections = pipeline.detect(frame, plan)
        t1 = time.perf_counter()
        if i == 0:
            detections = detections + _enrollment_boxes(detections, sequence)
        boxes = [d.box for d in detections]
        t2 = time.perf_counter()
        embeddings = (
            np.asarray(perception.embedder.embed(frame, boxes), dtype=np.float32)
            if boxes
            else np.zeros((0, perception.embedder.dim), np.float32)
        )
        t3 = time.perf_counter()
        if guided and i == 0:
            guide.start(frame, first, detections, embeddings, sequence.time(i))
        elif guided:
            guide.step(frame, detections, embeddings, sequence.time(i))
        frames.append(FrameInputs(tuple(detections), embeddings, (t1 - t0) * 1e3, (t3 - t2) * 1e3, plan.rois))
        if on_frame is not None:
            on_frame()
    return Recording(sequence.name, tuple(frames))


def _enrollment_boxes(detections: Sequence[Detection], sequence: BenchSequence) -> list[Detection]:
    added: list[Detection] = []
    for truth in sequence.actors.values():
        first = truth[0]
        if first is None:
            continue
        if select_enrollment(detections, box=first) is None:
            added.append(Detection(first, ENROLLMENT_SCORE, "person"))
    return added
