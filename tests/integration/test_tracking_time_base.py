"""The tracker's durations are in seconds from the tuned rate up: real footage with every frame repeated
three times at three times the rate gives the same result per original frame. (Below the tuned rate a
frame is one look, so the 10 fps take is given at 30 fps here; docs/benchmarks.md, Time base.)"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from lookout.bench.harness import image_source, run_actor
from lookout.bench.metrics import score_frame
from lookout.bench.peers.lookout import LookOutTracker
from lookout.bench.record import load_or_record
from lookout.bench.sequences import load
from lookout.bench.track import load_perception
from lookout.settings import load_settings

REPEAT = 3
SEQUENCES = (("uav123_10fps/group3_2", 30.0), ("otb/Human3_f0001-0199", None))
"""An aerial take with full occlusions (losses and recoveries), given at 30 fps (it is 10 fps: below the
tuned rate a frame counts as one look, so there 10 -> 30 fps is not meant to be invariant), and a 30 fps
one with a walker hidden by a pole (coasting and the template locator); (name, rate to give it at)."""


@pytest.mark.slow
@pytest.mark.data
@pytest.mark.parametrize(("name", "fps"), SEQUENCES)
def test_three_times_the_frame_rate_gives_the_same_result_per_frame(
    tracking_root: Path, name: str, fps: float | None
) -> None:
    settings = load_settings(vision={"threads": 1})
    identity, perception = load_perception(settings)
    sequence = load(tracking_root / name, tracking_root)
    sequence = replace(sequence, fps=fps or sequence.fps)
    recording, _ = load_or_record(
        sequence, perception, identity, settings.cache, "lookout", embedder=settings.vision.embedder
    )
    actor = next(iter(sequence.actors))
    truth = sequence.actors[actor]
    read = image_source(sequence)
    slow = run_actor(LookOutTracker(), sequence, actor, recording, read)
    reference = [s.outcome == "TP" for s in slow.scores]
    # The same take at REPEAT times the rate, every frame after the enrollment frame given REPEAT times
    # (copy c of frame k at k / fps + c / (REPEAT fps)) with the same recorded detections; each original
    # frame is scored on its first copy.
    fast = LookOutTracker()
    fast.start(read(0), slow.start_box, recording.frames[0].detections, recording.frames[0].embeddings, 0.0)
    repeated = []
    for k in range(1, len(sequence)):
        inputs, frame = recording.frames[k], read(k)
        answers = [
            fast.step(
                frame, inputs.detections, inputs.embeddings, sequence.time(k) + c / (REPEAT * sequence.fps)
            )
            for c in range(REPEAT)
        ]
        first = answers[0]
        score = score_frame(first.box if first else None, truth[k], sequence.frame_size)
        repeated.append(score.outcome == "TP")
    tp_slow = sum(reference) / len(reference)
    tp_fast = sum(repeated) / len(repeated)
    agree = sum(a == b for a, b in zip(reference, repeated, strict=True)) / len(reference)
    assert tp_slow > 0.2  # the take exercises the tracker (it is not lost from the start)
    assert abs(tp_fast - tp_slow) <= 0.03, f"{name}: TP {tp_slow:.3f} at its rate, {tp_fast:.3f} at 3x"
    assert agree >= 0.95, f"{name}: only {agree:.1%} of frames agree between 1x and 3x"
