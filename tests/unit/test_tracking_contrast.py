"""Identity by contrast: companions seen beside an actor keep it from recovering or sliding onto them."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from lookout.observations import ActorObservation, Detection
from lookout.tracking.config import TrackerConfig
from lookout.tracking.contrast import Bystanders, nearest
from lookout.tracking.tracker import Tracker


def _update(tracker: Tracker, *args: Any, **kwargs: Any) -> dict[str, ActorObservation]:
    """One update a tenth of a second after the tracker's last (10 fps)."""
    now = tracker.now if tracker.now is not None else 0.0
    return tracker.update(*args, t=now + 0.1, **kwargs)


DIM = 16
FRAME = (640, 360)


def _look(rng: np.random.Generator, base: np.ndarray, noise: float = 0.01) -> np.ndarray:
    e = base + rng.normal(scale=noise, size=DIM)
    return (e / np.linalg.norm(e)).astype(np.float32)


def _pair(similarity: float) -> tuple[np.ndarray, np.ndarray]:
    """Two unit looks whose cosine similarity is `similarity` (look-alikes when it is near 1)."""
    a = np.zeros(DIM)
    a[0] = 1.0
    b = np.zeros(DIM)
    b[0], b[1] = similarity, np.sqrt(1 - similarity**2)
    return a, b


def _config(ratio: float) -> TrackerConfig:
    # Gates wide enough that the companion passes them: only the contrast test can tell the two apart.
    return TrackerConfig(max_min_appearance_cost=0.3, max_avg_appearance_cost=0.35, contrast_ratio=ratio)


def _walk_together(tracker: Tracker, rng: np.random.Generator, a: np.ndarray, b: np.ndarray) -> None:
    for t in range(10):
        dets = [Detection((100 + 2 * t, 100, 40, 100), 0.9), Detection((300 + 2 * t, 100, 40, 100), 0.9)]
        _update(tracker, dets, np.stack([_look(rng, a), _look(rng, b)]), FRAME)


def _lost_then_companion_walks_on(ratio: float) -> list[str]:
    rng = np.random.default_rng(0)
    a, b = _pair(0.85)  # cosine distance 0.15: within the gates
    tracker = Tracker(_config(ratio))
    tracker.enroll("red", (100, 100, 40, 100), _look(rng, a))
    _walk_together(tracker, rng, a, b)
    states = []
    for t in range(10, 22):  # the actor is hidden; its companion walks on
        det = [Detection((300 + 2 * t, 100, 40, 100), 0.9)]
        states.append(_update(tracker, det, _look(rng, b)[None, :], FRAME)["red"].state)
    return states


def test_a_lost_actor_is_not_recovered_on_the_companion_seen_beside_it() -> None:
    assert _lost_then_companion_walks_on(0.0)[-1] == "tracked"  # the paper's tracker follows the look-alike
    assert set(_lost_then_companion_walks_on(1.0)) == {"lost"}


def test_a_lost_actor_is_recovered_on_its_own_look_even_on_a_companion_s_track() -> None:
    rng = np.random.default_rng(1)
    a, b = _pair(0.85)
    tracker = Tracker(_config(1.0))
    tracker.enroll("red", (100, 100, 40, 100), _look(rng, a))
    _walk_together(tracker, rng, a, b)
    for _ in range(3):  # both hidden: the companion's track waits where it was
        _update(tracker, [], np.empty((0, DIM), np.float32), FRAME)
    assert tracker.status("red").state == "lost"
    margins = []
    for _ in range(6):  # the actor steps out where the companion's track expects the companion
        out = _update(tracker, [Detection((318, 100, 40, 100), 0.9)], _look(rng, a)[None, :], FRAME)["red"]
        margins.append(tracker.margin("red"))
    assert out.state == "tracked"
    assert out.box is not None
    assert abs(out.box[0] - 318) < 5
    assert margins[0] is not None
    assert margins[0] > 0.5  # far nearer its own gallery than the companion's looks
    assert margins[-1] is None  # tracked again on IoU alone, no companion's track involved


def _companion_steps_into_the_actor_s_place(ratio: float) -> list[tuple[float, float, float, float] | None]:
    """The companion walks into the actor's box while the detector misses the (hidden) actor."""
    rng = np.random.default_rng(2)
    a, b = _pair(0.85)
    tracker = Tracker(_config(ratio))
    tracker.enroll("red", (100, 100, 40, 100), _look(rng, a))
    for t in range(10):  # the companion comes closer, beside the actor
        dets = [Detection((100, 100, 40, 100), 0.9), Detection((220 - 6 * t, 100, 40, 100), 0.9)]
        _update(tracker, dets, np.stack([_look(rng, a), _look(rng, b)]), FRAME)
    boxes = []
    for t in range(8):  # the actor is hidden behind it; the companion's box slides over the actor's
        det = [Detection((160 - 8 * t, 100, 40, 100), 0.9)]
        obs = _update(tracker, det, _look(rng, b)[None, :], FRAME)["red"]
        boxes.append(obs.box if obs.visible else None)
    return boxes


def test_an_identity_switch_onto_a_companion_s_track_needs_evidence() -> None:
    assert any(box is not None for box in _companion_steps_into_the_actor_s_place(0.0))
    assert all(box is None for box in _companion_steps_into_the_actor_s_place(1.0))


def _companion_passes_in_front(ratio: float) -> list[tuple[float, float, float, float]]:
    """The companion, seen apart, walks through the actor's place: one merged box holds both for three
    updates (the actor's look), then the companion walks on alone (the detector misses the hidden
    actor). The actor's last matched boxes from the split on."""
    rng = np.random.default_rng(3)
    a, b = _pair(0.85)
    tracker = Tracker(_config(ratio))
    tracker.enroll("red", (200, 100, 40, 100), _look(rng, a))
    last = []
    for t in range(14):
        x = 100 + 10 * t  # the companion, 100 px/s to the right
        if t < 6:
            dets = [Detection((200, 100, 40, 100), 0.9), Detection((x, 100, 40, 100), 0.9)]
            looks = np.stack([_look(rng, a), _look(rng, b)])
        elif t < 9:  # merged: one box over both, which the actor's look dominates
            dets, looks = [Detection((x, 100, 240 - x, 100), 0.9)], _look(rng, a)[None, :]
        else:
            dets, looks = [Detection((x, 100, 40, 100), 0.9)], _look(rng, b)[None, :]
        _update(tracker, dets, looks, FRAME)
        if t >= 9:
            last.append(tracker.last_detection("red"))
    return last


def test_a_companion_merged_with_the_actor_is_still_someone_else_when_it_walks_out() -> None:
    # The actor took the merged box that continued the companion's track: the track is held, not taken
    # for the actor's, so the companion walking out of the actor's place is tested against its looks.
    assert all(box[2] != 40 for box in _companion_passes_in_front(1.0))
    assert _companion_passes_in_front(0.0)[-1] == (230, 100, 40, 100)  # without the test: a switch


def test_anonymous_tracks_follow_detections_no_actor_took() -> None:
    people = Bystanders(min_iou=0.3, hold_s=0.15)
    first = np.array([[0, 0, 10, 20], [100, 0, 10, 20], [50, 0, 10, 20]], dtype=np.float64)
    persons = np.array([True, True, False])  # the third is not a person: it never starts a track
    people.update(first, persons, people.claims(first, persons, 0.0), taken={}, t=0.0)
    assert len(people.tracks) == 2
    moved = np.array([[102, 0, 10, 20], [2, 0, 10, 20]], dtype=np.float64)
    both = np.array([True, True])
    claims = people.claims(moved, both, 0.1)
    assert claims == {0: 1, 1: 0}
    people.update(moved, both, claims, taken={0: "red"}, t=0.1)  # red took the second track's detection
    assert [t.box[0] for t in people.tracks] == [2.0]
    assert people.tracks[0].velocity[0] == pytest.approx(20.0)  # 2 px in 0.1 s
    assert people.tracks[0].predicted(0.2)[0] == pytest.approx(4.0)
    none = np.zeros(0, dtype=np.bool_)
    people.update(np.empty((0, 4)), none, {}, set(), t=0.2)
    assert len(people.tracks) == 1  # unseen for 0.1 s: held
    people.update(np.empty((0, 4)), none, {}, set(), t=0.3)
    assert people.tracks == []  # unseen for longer than hold_s


def test_a_companion_whose_detection_its_actor_took_is_held_unseen() -> None:
    people = Bystanders(min_iou=0.3, hold_s=0.15)
    boxes = np.array([[0, 0, 10, 20], [100, 0, 10, 20]], dtype=np.float64)
    both = np.array([True, True])
    people.update(boxes, both, {}, taken={}, t=0.0)
    people.tracks[0].beside.add("red")  # the first was seen apart from red: not red
    claims = people.claims(boxes, both, 0.1)
    people.update(boxes, both, claims, taken={0: "red", 1: "red"}, t=0.1)
    assert [(t.box[0], t.detection) for t in people.tracks] == [(0.0, None)]  # the other one was red
    one, alone = boxes[:1], both[:1]
    people.update(one, alone, people.claims(one, alone, 0.2), taken={0: "blue"}, t=0.2)
    assert people.tracks == []  # blue took it, and it was never seen apart from blue: it was blue


def test_nearest_orders_boxes_by_centre_distance() -> None:
    boxes = np.array([[100, 0, 10, 10], [20, 0, 10, 10], [50, 0, 10, 10]], dtype=np.float64)
    assert nearest(boxes, (0, 0, 10, 10), 2) == [1, 2]


def _embedding_requests(config: TrackerConfig, steps: int = 10) -> tuple[list[list[list[int]]], list[Any]]:
    """Two actors walking apart with a companion between them: per update, the detection indices of each
    embedder call, and the observations."""
    rng = np.random.default_rng(2)
    looks = [_look(rng, np.eye(DIM)[k]) for k in range(3)]
    tracker = Tracker(config)
    tracker.enroll("red", (100, 100, 40, 100), looks[0])
    tracker.enroll("blue", (500, 100, 40, 100), looks[2])
    requests: list[list[list[int]]] = []
    observed = []
    for t in range(steps):
        dets = [Detection((x + 2 * t, 100, 40, 100), 0.9) for x in (100, 300, 500)]
        calls: list[list[int]] = []

        def embed(indices: Any, calls: list[list[int]] = calls) -> np.ndarray:
            calls.append(list(indices))
            return np.stack([_look(rng, np.eye(DIM)[j], 0.0) for j in indices])

        observed.append(_update(tracker, dets, embed, FRAME))
        requests.append(calls)
    return requests, observed


def test_a_companion_far_beyond_a_tracked_actor_s_gate_is_embedded_only_for_its_look() -> None:
    base = TrackerConfig(contrast_ratio=1.0, batch_looks=False)
    eager, eager_obs = _embedding_requests(replace(base, reachable_contests_only=False))
    lazy, lazy_obs = _embedding_requests(base)
    assert lazy_obs == eager_obs
    companion = [sum(1 in call for call in update) for update in lazy]
    assert companion == [1, 0, 0, 0, 0, 1, 0, 0, 0, 0]  # its look, every bystander_look_s (0.5 s)
    assert all(sum(1 in call for call in update) == 1 for update in eager[1:])  # for the contrast test


def test_the_looks_an_update_keeps_are_embedded_in_one_call_and_a_shared_companion_once() -> None:
    base = TrackerConfig(contrast_ratio=1.0)
    batched, batched_obs = _embedding_requests(base)
    apart, apart_obs = _embedding_requests(replace(base, batch_looks=False))
    assert batched_obs == apart_obs
    assert all(len(update) == 1 for update in batched)  # offers and the companion's look together
    assert sorted(batched[0][0]) == [0, 1, 2]  # red's and blue's offers, the companion beside both once
    assert len(apart[0]) == 3  # one call per offer, one for the companion's look
