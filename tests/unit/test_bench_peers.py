"""Peer tracker adapters: who they follow, and that a multi-object peer stops once its track is gone."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.bench import peers
from lookout.bench.metrics import iou
from lookout.bench.peers import opencv
from lookout.bench.peers.base import best_fit
from lookout.observations import Box, Detection

SIZE = (160, 120)
GONE = range(20, 70)
"""Frames with the target out of view: longer than every peer's lost-track lifetime (30)."""
MOTION_PEERS = ("sort", "bytetrack", "ocsort", "botsort", "deepsort")


def _target(i: int) -> Box:
    return (10.0 + i * 0.5, 30.0, 16.0, 40.0) if i < GONE.start else (110.0, 40.0, 16.0, 40.0)


def _scene(i: int) -> tuple[list[Detection], np.ndarray]:
    dets = [Detection((130.0, 70.0, 16.0, 40.0), 0.9)]  # a standing distractor
    codes = [np.array([0.0, 1.0, 0.0], np.float32)]
    if i not in GONE:
        dets.append(Detection(_target(i), 0.9))
        codes.append(np.array([1.0, 0.0, 0.0], np.float32))
    return dets, np.stack(codes)


def _run(name: str) -> list[Box | None]:
    tracker = peers.make(name)
    frame = np.zeros((SIZE[1], SIZE[0], 3), np.uint8)
    dets, codes = _scene(0)
    tracker.start(frame, _target(0), dets, codes, 0.0)
    out: list[Box | None] = []
    for i in range(1, 100):
        dets, codes = _scene(i)
        answer = tracker.step(frame, dets, codes, i / 10.0)  # the rate the durations were tuned at
        out.append(answer.box if answer else None)
    return out


def _require(name: str) -> None:
    why = peers.unavailable(name)
    if why:
        pytest.fail(f"{name} should be installed by scripts/bootstrap: {why}")


def test_best_fit_picks_the_most_overlapping_detection() -> None:
    dets = [Detection((0, 0, 10, 10), 0.9), Detection((4, 0, 10, 10), 0.5), Detection((50, 50, 5, 5), 0.9)]
    assert best_fit(dets, (5, 0, 10, 10)) == 1
    assert best_fit(dets, (100, 100, 5, 5)) is None


@pytest.mark.parametrize("name", [*MOTION_PEERS, "norfair", "lookout"])
def test_detection_peers_follow_the_enrolled_actor_not_the_distractor(name: str) -> None:
    _require(name)
    answers = _run(name)
    before = [(i, a) for i, a in enumerate(answers, start=1) if i < GONE.start]
    right = sum(1 for i, a in before if a is not None and iou(a, _target(i)) >= 0.5)
    assert right >= len(before) - 8  # a peer may hold a new track back for a few frames (norfair: 7)
    assert all(a is None or iou(a, (130.0, 70.0, 16.0, 40.0)) < 0.5 for a in answers)


@pytest.mark.parametrize("name", MOTION_PEERS)
def test_multi_object_peer_answers_nothing_once_its_track_is_gone(name: str) -> None:
    _require(name)
    answers = _run(name)
    assert all(a is None for a in answers[GONE.stop + 5 :])


def test_lookout_recovers_the_actor_by_appearance_after_the_gap() -> None:
    answers = _run("lookout")
    after = answers[GONE.stop + 5 :]
    assert sum(1 for a in after if a is not None and iou(a, _target(99)) >= 0.5) >= len(after) - 2


@pytest.mark.parametrize("name", ["opencv-mil", "opencv-kcf", "opencv-csrt", "opencv-medianflow"])
def test_the_opencv_peers_follow_a_textured_target(name: str) -> None:
    _require(name)  # KCF, CSRT, MedianFlow: the contrib build scripts/bootstrap puts in .venv-peers
    rng = np.random.default_rng(1)
    background = rng.integers(0, 60, (SIZE[1], SIZE[0], 3), dtype=np.uint8)
    patch = np.kron(rng.integers(0, 255, (5, 2, 3)), np.ones((8, 8, 1))).astype(np.uint8)
    tracker = peers.make(name)
    right = 0
    for i in range(20):
        frame = background.copy()
        x = 20 + i
        frame[30:70, x : x + 16] = patch
        if i == 0:
            tracker.start(frame, (float(x), 30.0, 16.0, 40.0), [], np.zeros((0, 3), np.float32), 0.0)
            continue
        answer = tracker.step(frame, [], np.zeros((0, 3), np.float32), i / 30.0)
        right += answer is not None and iou(answer.box, (float(x), 30.0, 16.0, 40.0)) >= 0.5
    assert right >= 15


def test_the_contrib_peers_run_apart_and_leave_this_cv2_alone() -> None:
    _require("opencv-kcf")
    before = cv2.__file__
    tracker = peers.make("opencv-kcf")
    assert isinstance(tracker, opencv.OpenCvTracker)
    assert tracker.in_worker or opencv.factory("kcf") is not None
    assert cv2.__file__ == before


def test_a_missing_contrib_build_is_reported_as_unavailable(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    if opencv.factory("kcf") is not None:
        pytest.skip("this cv2 has KCF itself")
    monkeypatch.setenv(opencv.CONTRIB_ENV, str(tmp_path))
    assert "scripts/bootstrap installs it" in (peers.unavailable("opencv-kcf") or "")


def test_unknown_trackers_are_reported_not_raised() -> None:
    assert "unknown tracker" in (peers.unavailable("nope") or "")
