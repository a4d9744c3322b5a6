"""The tracker's durations are in seconds: real footage with every frame repeated three times at three
times the rate gives the same result per original frame."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from lookout.bench.cache import Recording
from lookout.bench.harness import ActorRun, image_source, run_actor
from lookout.bench.peers.lookout import LookOutTracker
from lookout.bench.record import load_or_record
from lookout.bench.sequences import Sequence, load
from lookout.bench.track import load_perception
from lookout.settings import load_settings

REPEAT = 3
SEQUENCES = ("uav123_10fps/group3_2", "otb/Human3_f0001-0199")
"""A 10 fps aerial take with full occlusions (losses and recoveries) and a 30 fps one with a walker
hidden by a pole (coasting and the template locator)."""


def _repeated(sequence: Sequence, recording: Recording) -> tuple[Sequence, Recording]:
    """Every frame REPEAT times, at REPEAT times the rate: the detections of each copy are identical."""
    frames = tuple(f for f in sequence.frames for _ in range(REPEAT))
    actors = {a: tuple(b for b in boxes for _ in range(REPEAT)) for a, boxes in sequence.actors.items()}
    fast = replace(sequence, frames=frames, actors=actors, fps=sequence.fps * REPEAT)
    inputs = tuple(f for f in recording.frames for _ in range(REPEAT))
    return fast, replace(recording, frames=inputs)


def _tp(run: ActorRun, every: int = 1, offset: int = 0) -> list[bool]:
    """Whether each of every `every`-th score from `offset` on is a true positive."""
    return [s.outcome == "TP" for s in run.scores[offset::every]]


@pytest.mark.slow
@pytest.mark.data
@pytest.mark.parametrize("name", SEQUENCES)
def test_three_times_the_frame_rate_gives_the_same_result_per_frame(tracking_root: Path, name: str) -> None:
    settings = load_settings(vision={"threads": 1})
    identity, perception = load_perception(settings)
    sequence = load(tracking_root / name, tracking_root)
    recording, _ = load_or_record(
        sequence, perception, identity, settings.cache, "lookout", embedder=settings.vision.embedder
    )
    actor = next(iter(sequence.actors))
    slow = run_actor(LookOutTracker(), sequence, actor, recording, image_source(sequence))
    fast_sequence, fast_recording = _repeated(sequence, recording)
    fast = run_actor(LookOutTracker(), fast_sequence, actor, fast_recording, image_source(fast_sequence))
    reference = _tp(slow)
    # fast.scores[i] is fast frame i + 1; original frame k's last copy is fast frame REPEAT * k + 2.
    repeated = _tp(fast, REPEAT, 2 * REPEAT - 2)
    assert len(repeated) == len(reference)
    tp_slow = sum(reference) / len(reference)
    tp_fast = sum(repeated) / len(repeated)
    agree = sum(a == b for a, b in zip(reference, repeated, strict=True)) / len(reference)
    # the take exercises the tracker (it is not lost from the start); the contrast test gives up Human3's
    # walker at its pole more often (TP 0.288 in the development harness, docs/benchmarks.md)
    assert tp_slow > 0.25
    assert abs(tp_fast - tp_slow) <= 0.03, f"{name}: TP {tp_slow:.3f} at its rate, {tp_fast:.3f} at 3x"
    assert agree >= 0.97, f"{name}: only {agree:.1%} of frames agree between 1x and 3x"
