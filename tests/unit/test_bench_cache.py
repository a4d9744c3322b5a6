"""Recordings survive the .npz round trip; failure windows group nearby failure frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lookout.bench import cache
from lookout.bench.cache import FrameInputs, Recording
from lookout.bench.harness import ActorRun
from lookout.bench.metrics import FrameScore
from lookout.bench.report import failure_windows
from lookout.errors import DataError
from lookout.observations import Detection


def _recording() -> Recording:
    a = FrameInputs(
        (Detection((1.5, 2.0, 3.0, 4.0), 0.9, "person"), Detection((5.0, 6.0, 7.0, 8.0), 0.4, "car")),
        np.eye(2, 4, dtype=np.float32),
        12.5,
        3.0,
    )
    empty = FrameInputs((), np.zeros((0, 4), np.float32), 10.0, 0.0, ((0.0, 0.0, 96.0, 96.0),))
    return Recording("otb/Walk", (a, empty, a))


def test_round_trip_keeps_detections_encodings_timings_and_rois(tmp_path: Path) -> None:
    original = _recording()
    path = cache.cache_path(tmp_path, original.sequence, cache.cache_key({"k": 1}))
    cache.save(original, path)
    loaded = cache.load(path)
    assert loaded.sequence == "otb/Walk"
    assert len(loaded) == 3
    for got, want in zip(loaded.frames, original.frames, strict=True):
        assert got.detections == want.detections
        assert np.array_equal(got.embeddings, want.embeddings)
        assert (got.detect_ms, got.embed_ms, got.rois) == (want.detect_ms, want.embed_ms, want.rois)
    assert loaded.frames[0].embed_ms_per_detection == pytest.approx(1.5)


def test_cache_key_changes_with_any_part() -> None:
    assert cache.cache_key({"a": 1, "b": 2}) == cache.cache_key({"b": 2, "a": 1})
    assert cache.cache_key({"a": 1}) != cache.cache_key({"a": 2})


def test_unreadable_recording_is_a_data_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DataError, match="unreadable recording"):
        cache.load(bad)


def test_failure_windows_merge_close_frames_longest_first() -> None:
    outcomes = ["TP", "FP", "FP", "TP", "TP", "FP", "TP", "TP", "TP", "TP", "FP", "MT"]
    scores = tuple(FrameScore(o, 0.0, 0.0) for o in outcomes)  # type: ignore[arg-type]
    run = ActorRun("s", "actor", "t", 0, (0, 0, 1, 1), (None,) * len(scores), scores, (0.0,) * len(scores))
    windows = failure_windows(run)
    assert [(w.start, w.end, w.frames) for w in windows] == [(2, 6, 3), (11, 11, 1)]
    assert [(w.start, w.end) for w in failure_windows(run, "MT")] == [(12, 12)]
