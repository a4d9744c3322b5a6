"""The tracker on hand-built scenes: IoU tracking, crowding, occlusion, recovery, galleries, ROIs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from lookout.errors import ConfigError, DataError
from lookout.observations import ActorObservation, Box, Detection
from lookout.tracking.config import TUNED_FPS, TrackerConfig
from lookout.tracking.embeddings import EmbeddingSource
from lookout.tracking.enrollment import select_enrollment
from lookout.tracking.tracker import LocateFn, Tracker

DIM = 32
FRAME = (640, 360)
DT = 1 / TUNED_FPS  # frames at the rate the tracker's defaults were tuned at


class People:
    """Identities with fixed appearance directions; encodings get a little seeded noise."""

    def __init__(self, n: int, seed: int = 0, noise: float = 0.02) -> None:
        self.rng = np.random.default_rng(seed)
        v = self.rng.normal(size=(n, DIM))
        self.looks = v / np.linalg.norm(v, axis=1, keepdims=True)
        self.noise = noise

    def encode(self, who: int) -> np.ndarray:
        e = self.looks[who] + self.rng.normal(scale=self.noise, size=DIM)
        return (e / np.linalg.norm(e)).astype(np.float32)

    def frame(self, placed: Sequence[tuple[int, Box]]) -> tuple[list[Detection], np.ndarray]:
        dets = [Detection(box, 0.9) for _, box in placed]
        embs = np.stack([self.encode(who) for who, _ in placed]) if placed else np.empty((0, DIM))
        return dets, embs.astype(np.float32)


def _update(
    tracker: Tracker,
    detections: list[Detection],
    embeddings: EmbeddingSource,
    frame: tuple[int, int],
    locate: LocateFn | None = None,
) -> dict[str, ActorObservation]:
    """One update DT after the tracker's latest (frames at the rate the defaults were tuned at)."""
    return tracker.update(detections, embeddings, frame, locate, t=(tracker.now or 0.0) + DT)


def _enrolled(
    people: People, boxes: dict[str, tuple[int, Box]], config: TrackerConfig | None = None
) -> Tracker:
    tracker = Tracker(config)
    for actor, (who, box) in boxes.items():
        tracker.enroll(actor, box, people.encode(who))
    return tracker


def test_tracks_a_moving_actor_by_iou_and_ignores_a_distractor() -> None:
    people = People(2)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    for t in range(20):
        dets, embs = people.frame([(1, (400, 100, 40, 100)), (0, (100 + 4 * t, 100, 40, 100))])
        obs = _update(tracker, dets, embs, FRAME)["red"]
        assert obs.state == "tracked"
        assert obs.box is not None
        assert abs(obs.box[0] - (100 + 4 * t)) < 12


def test_uncrowded_tracking_embeds_only_the_matched_detection_for_the_gallery() -> None:
    people = People(3)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    asked: list[list[int]] = []

    def embed(indices: Sequence[int]) -> np.ndarray:
        asked.append(list(indices))
        return np.stack([people.encode([1, 0, 2][j]) for j in indices])

    dets = [
        Detection((400, 100, 40, 100), 0.9),
        Detection((102, 100, 40, 100), 0.9),
        Detection((250, 50, 40, 100), 0.9),
    ]
    _update(tracker, dets, embed, FRAME)
    assert asked == [[1]]
    quiet = Tracker(TrackerConfig(gallery_interval_s=100.0))
    quiet.enroll("red", (100, 100, 40, 100), people.encode(0))
    _update(quiet, dets, embed, FRAME)  # first offer happens on the first update
    asked.clear()
    _update(quiet, dets, embed, FRAME)
    assert asked == []
    assert quiet.embedded_last_update == 0


def test_crowded_actor_keeps_its_id_by_appearance_when_boxes_cross() -> None:
    people = People(2)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    for t in range(30):
        red = (100 + 5 * t, 100, 40, 100)
        other = (250 - 5 * t, 100, 40, 100)
        dets, embs = people.frame([(1, other), (0, red)])
        obs = _update(tracker, dets, embs, FRAME)["red"]
        if obs.box is not None:
            iou_red = _iou(obs.box, red)
            assert iou_red > 0.5, f"frame {t}: red box drifted to the other person"


def test_distractor_is_never_taken_while_the_actor_is_hidden() -> None:
    people = People(2)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    for _ in range(5):
        dets, embs = people.frame([(0, (100, 100, 40, 100))])
        _update(tracker, dets, embs, FRAME)
    _update(tracker, *people.frame([]), FRAME)  # red goes behind something: lost
    for _ in range(30):  # another person then stands where red was
        dets, embs = people.frame([(1, (102, 100, 40, 100))])
        obs = _update(tracker, dets, embs, FRAME)["red"]
        assert obs.state == "lost"
        assert obs.box is None


def test_actor_is_recovered_anywhere_after_a_long_loss_in_four_updates() -> None:
    people = People(2)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    for _ in range(10):
        _update(tracker, *people.frame([(1, (300, 100, 40, 100))]), FRAME)
    states = []
    for _ in range(5):  # red reappears far from where it was lost (no motion gating)
        obs = _update(tracker, *people.frame([(1, (300, 100, 40, 100)), (0, (550, 200, 40, 100))]), FRAME)
        states.append(obs["red"].state)
    assert states == ["recovering", "recovering", "recovering", "tracked", "tracked"]
    assert obs["red"].box is not None
    assert _iou(obs["red"].box, (550, 200, 40, 100)) > 0.8


def test_short_detector_hiccup_recovers_in_two_updates() -> None:
    people = People(1)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    _update(tracker, *people.frame([(0, (100, 100, 40, 100))]), FRAME)
    states = [_update(tracker, *people.frame([]), FRAME)["red"].state for _ in range(2)]
    states += [
        _update(tracker, *people.frame([(0, (100, 100, 40, 100))]), FRAME)["red"].state for _ in range(2)
    ]
    assert states == ["lost", "lost", "recovering", "tracked"]


def test_encodings_join_the_gallery_only_when_uncrowded() -> None:
    people = People(2, noise=0.05)
    for config, expect_growth in (
        (TrackerConfig(), False),
        (TrackerConfig.ablated("faulty_encodings"), True),
    ):
        tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, config)
        for _ in range(10):  # crowded: another person overlaps red all the time
            _update(tracker, *people.frame([(0, (100, 100, 40, 100)), (1, (120, 100, 40, 100))]), FRAME)
        assert (tracker.gallery("red").live_size > 0) is expect_growth
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    for _ in range(10):
        _update(tracker, *people.frame([(0, (100, 100, 40, 100))]), FRAME)
    assert tracker.gallery("red").live_size > 0


def test_three_actors_among_other_people_keep_their_ids() -> None:
    people = People(6)
    start = {"a": (0, (50, 100, 30, 90)), "b": (1, (200, 100, 30, 90)), "c": (2, (350, 100, 30, 90))}
    tracker = _enrolled(people, start)
    rng = np.random.default_rng(5)
    for t in range(60):
        placed = [(who, (box[0] + 2 * t, box[1], box[2], box[3])) for who, box in start.values()]
        placed += [(k, (float(rng.uniform(0, 600)), float(rng.uniform(0, 260)), 30, 90)) for k in (3, 4, 5)]
        order = rng.permutation(len(placed))
        dets, embs = people.frame([placed[k] for k in order])
        out = _update(tracker, dets, embs, FRAME)
        for actor, (_who, box) in start.items():
            o = out[actor]
            if o.box is not None:
                assert _iou(o.box, (box[0] + 2 * t, box[1], box[2], box[3])) > 0.5, (t, actor)
    assert all(out[a].state == "tracked" for a in start)


def test_detection_of_another_kind_is_not_matched() -> None:
    people = People(1)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    obs = _update(
        tracker, [Detection((100, 100, 40, 100), 0.9, "car")], people.frame([(0, (0, 0, 1, 1))])[1], FRAME
    )
    assert obs["red"].state == "lost"


def test_same_seed_same_output() -> None:
    def run() -> list[Box | None]:
        people = People(3, seed=4, noise=0.2)
        tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, TrackerConfig(gallery_size=5, seed=9))
        boxes = []
        for t in range(40):
            hidden = 15 <= t < 25
            placed = [(1, (300, 100, 40, 100))] + ([] if hidden else [(0, (100 + t, 100, 40, 100))])
            boxes.append(_update(tracker, *people.frame(placed), FRAME)["red"].box)
        return boxes

    assert run() == run()


def test_regions_of_interest_follow_the_actor_and_widen_while_lost() -> None:
    people = People(1)
    tracker = _enrolled(people, {"red": (0, (300, 100, 20, 60))})
    _update(tracker, *people.frame([(0, (300, 100, 20, 60))]), FRAME)
    (roi,) = tracker.regions_of_interest(FRAME)
    assert roi[2] == roi[3] == pytest.approx(90.0)  # 1.5 box heights
    assert roi[0] < 310 < roi[0] + roi[2]
    assert roi[1] < 130 < roi[1] + roi[3]
    sides = []
    for _ in range(3):
        _update(tracker, [], np.empty((0, DIM), np.float32), FRAME)
        sides.append(tracker.regions_of_interest(FRAME)[0][2])
    assert sides[0] < sides[1] < sides[2] <= FRAME[1]
    for _ in range(20):
        _update(tracker, [], np.empty((0, DIM), np.float32), FRAME)
    assert tracker.regions_of_interest(FRAME)[0][2] == pytest.approx(90.0 * 2.0)  # roi_max_growth
    x, y, w, h = tracker.regions_of_interest(FRAME)[0]
    assert x >= 0
    assert y >= 0
    assert x + w <= FRAME[0]
    assert y + h <= FRAME[1]


def test_enrollment_from_a_box_or_a_point() -> None:
    dets = [
        Detection((0, 0, 100, 200), 0.9),
        Detection((20, 20, 30, 60), 0.9),
        Detection((300, 0, 40, 90), 0.8),
    ]
    assert select_enrollment(dets, box=(298, 2, 40, 88)) == 2
    assert select_enrollment(dets, box=(500, 200, 40, 90)) is None  # no detection fits: the box itself
    assert select_enrollment(dets, point=(30, 40)) == 1  # the smallest box holding the point
    with pytest.raises(DataError, match="no detection contains"):
        select_enrollment(dets, point=(600, 300))
    with pytest.raises(DataError, match="exactly one"):
        select_enrollment(dets)


def test_extended_enrollment_builds_the_frozen_set() -> None:
    people = People(1, noise=0.3)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))})
    tracker.set_extended_enrollment("red", True)
    for _ in range(10):
        _update(tracker, *people.frame([(0, (100, 100, 40, 100))]), FRAME)
    tracker.set_extended_enrollment("red", False)
    assert tracker.gallery("red").enrollment_size > 1
    assert tracker.gallery("red").live_size == 0
    with pytest.raises(DataError, match="not enrolled"):
        tracker.status("blue")


def _iou(a: Box, b: Box) -> float:
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / (a[2] * a[3] + b[2] * b[3] - inter)


def test_coasting_actor_keeps_a_predicted_box_through_missed_detections() -> None:
    people = People(1)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, TrackerConfig(coast_s=2 * DT))
    for t in range(1, 8):
        _update(tracker, *people.frame([(0, (100 + 5 * t, 100, 40, 100))]), FRAME)
    coasting = [_update(tracker, *people.frame([]), FRAME)["red"] for _ in range(2)]
    assert not any(o.visible for o in coasting)  # control and cues see only detector boxes
    boxes = [o.estimated_box for o in coasting]
    assert boxes[0] is not None
    assert boxes[1] is not None
    assert boxes[1][0] > boxes[0][0] > 135
    obs = _update(tracker, *people.frame([(0, (150, 100, 40, 100))]), FRAME)["red"]
    assert obs.state == "tracked"
    assert not tracker.status("red").coasting
    for _ in range(3):
        obs = _update(tracker, *people.frame([]), FRAME)["red"]
    assert obs.state == "lost"
    assert obs.box is None


def test_coasting_actor_takes_no_distractor_far_from_its_prediction() -> None:
    people = People(2)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, TrackerConfig(coast_s=3 * DT))
    _update(tracker, *people.frame([(0, (100, 100, 40, 100))]), FRAME)
    for _ in range(3):
        obs = _update(tracker, *people.frame([(1, (300, 100, 40, 100))]), FRAME)["red"]
        assert obs.box is not None
        assert _iou(obs.box, (100, 100, 40, 100)) > 0.8


def test_predicted_reference_follows_a_fast_actor_that_last_box_loses() -> None:
    people = People(1)
    runs = {}
    for reference in ("last", "predicted"):
        config = TrackerConfig(iou_reference=reference, smooth_process_noise=16 * TUNED_FPS**3)  # type: ignore[arg-type]
        tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, config)
        states, x = [], 100.0
        for t in range(1, 12):  # speeding up to 28 px per update: IoU with the last box falls below 0.3
            x += min(4.0 * t, 28.0)
            states.append(_update(tracker, *people.frame([(0, (x, 100, 40, 100))]), FRAME)["red"].state)
        runs[reference] = states
    assert "lost" in runs["last"]
    assert runs["predicted"] == ["tracked"] * 11


def test_a_found_look_holds_the_actor_for_template_s() -> None:
    people = People(1)
    config = TrackerConfig(coast_s=0.0, template_s=3 * DT)
    tracker = _enrolled(people, {"red": (0, (100, 100, 40, 100))}, config)
    asked: list[str] = []

    def locate(actor: str, predicted: Box) -> Box | None:
        asked.append(actor)
        return (predicted[0] + 2.0, predicted[1], 40.0, 100.0)

    held = [_update(tracker, *people.frame([]), FRAME, locate)["red"] for _ in range(4)]
    assert [o.state for o in held] == ["tracked", "tracked", "tracked", "lost"]
    assert [o.measured for o in held[:3]] == [False] * 3
    assert asked == ["red"] * 4
    states = [_update(tracker, *people.frame([]), FRAME, lambda a, p: None)["red"].state for _ in range(1)]
    assert states == ["lost"]


def _drifted(people: People, who: int, distance: float, seed: int) -> np.ndarray:
    """A unit encoding at cosine distance `distance` from `who`'s look."""
    rng = np.random.default_rng(seed)
    look = people.looks[who]
    other = rng.normal(size=DIM)
    other -= (other @ look) * look
    other /= np.linalg.norm(other)
    angle = np.arccos(1.0 - distance)
    return (np.cos(angle) * look + np.sin(angle) * other).astype(np.float32)


def _loose(**changes: object) -> TrackerConfig:
    """Strict gates 0.25 / 0.3, loose ones 0.05 wider, a loose recovery of 6 updates."""
    fields: dict[str, object] = {
        "max_min_appearance_cost": 0.25,
        "max_avg_appearance_cost": 0.3,
        "loose_recovery_margin": 0.05,
        "loose_recovery_s": 5 * DT,
    }
    return TrackerConfig(**{**fields, **changes})


def test_a_drifted_look_is_recovered_slowly_when_alone_and_not_beside_a_look_alike() -> None:
    cfg = _loose()
    people = People(2)
    box, other = (100.0, 100.0, 40.0, 100.0), (300.0, 100.0, 40.0, 100.0)
    for beside in (False, True):
        tracker = Tracker(cfg)
        tracker.enroll("red", box, people.looks[0])
        for _ in range(6):
            _update(tracker, [], np.empty((0, DIM), np.float32), FRAME)
        states = []
        for k in range(8):  # red is back, its look 0.28 from its gallery (between strict and loose)
            dets = [Detection(box, 0.9)] + ([Detection(other, 0.9)] if beside else [])
            looks = [_drifted(people, 0, 0.28, 10 + k)]
            looks += [_drifted(people, 0, 0.29, 100 + k)] if beside else []
            states.append(_update(tracker, dets, np.stack(looks), FRAME)["red"].state)
        if beside:
            assert states == ["lost"] * 8
        else:
            assert states == ["recovering"] * 5 + ["tracked"] * 3


def test_tracked_first_keeps_a_lost_look_alike_off_a_tracked_actor_s_detection() -> None:
    people = People(1)
    red, twin = (100.0, 100.0, 40.0, 100.0), (400.0, 100.0, 40.0, 100.0)
    looks = people.looks[:1].astype(np.float32)
    seen = {}
    for tracked_first in (False, True):
        tracker = Tracker(TrackerConfig(tracked_first=tracked_first))
        tracker.enroll("red", red, looks[0])
        tracker.enroll("twin", twin, looks[0])  # the same look: a look-alike actor, who has left
        seen[tracked_first] = [
            _update(tracker, [Detection(red, 0.9)], looks, FRAME)["red"].state for _ in range(6)
        ]
    assert "lost" in seen[False]  # one assignment: the lost twin's appearance-only cost takes red's box
    assert seen[True] == ["tracked"] * 6


def test_a_look_alike_that_a_tracked_actor_took_does_not_block_a_drifted_recovery() -> None:
    cfg = _loose(tracked_first=True)
    people = People(2)
    red, twin = (100.0, 100.0, 40.0, 100.0), (300.0, 100.0, 40.0, 100.0)
    seen = {}
    for enrolled_twin in (False, True):
        tracker = Tracker(cfg)
        tracker.enroll("red", red, people.looks[0])
        if enrolled_twin:  # the look-alike beside red is an enrolled actor, tracked by IoU
            tracker.enroll("twin", twin, _drifted(people, 0, 0.29, 99))
        for _ in range(6):  # red is hidden; the twin stays in view
            _update(tracker, [Detection(twin, 0.9)], _drifted(people, 0, 0.29, 99)[None], FRAME)
        states = []
        for k in range(8):  # red is back, 0.28 from its gallery; the twin, 0.29 from it, still there
            looks = np.stack([_drifted(people, 0, 0.28, 10 + k), _drifted(people, 0, 0.29, 99)])
            out = _update(tracker, [Detection(red, 0.9), Detection(twin, 0.9)], looks, FRAME)
            states.append(out["red"].state)
            if enrolled_twin:
                assert out["twin"].state == "tracked"
        seen[enrolled_twin] = states
    assert seen[False] == ["lost"] * 8  # an unknown look-alike beside red keeps the strict gates
    assert seen[True] == ["recovering"] * 5 + ["tracked"] * 3  # the tracked twin is known not to be red


def test_a_match_with_a_small_identity_margin_is_uncertain_and_teaches_the_gallery_nothing() -> None:
    people = People(3, noise=0.0)
    config = TrackerConfig(min_identity_margin=0.3)
    red, beside = (100.0, 100.0, 40.0, 100.0), (104.0, 100.0, 40.0, 100.0)  # IoU cost 0.18 apart
    twin = _enrolled(people, {"red": (0, red)}, config)
    looks = np.stack([people.encode(0), people.encode(0)])  # someone who looks just like red, overlapping
    out = _update(twin, [Detection(red, 0.9), Detection(beside, 0.9)], looks, FRAME)["red"]
    assert out.state == "tracked"
    assert out.uncertain
    assert out.standing == "uncertain"
    assert not out.visible
    assert twin.gallery("red").live_size == 0
    other = _enrolled(people, {"red": (0, red)}, config)
    looks = np.stack([people.encode(0), people.encode(1)])  # a different-looking person overlapping
    out = _update(other, [Detection(red, 0.9), Detection(beside, 0.9)], looks, FRAME)["red"]
    assert not out.uncertain
    assert out.visible
    assert TrackerConfig().min_identity_margin == 0.0  # off by default: no actor is ever uncertain


def test_the_reported_box_is_narrowed_about_its_centre_and_the_detector_box_is_followed() -> None:
    people = People(1)
    box = (100.0, 100.0, 40.0, 100.0)
    narrow = TrackerConfig(box_width_scale=0.5)
    reports: dict[float, list[Box]] = {}
    for scale in (1.0, 0.5):
        tracker = _enrolled(people, {"red": (0, box)}, TrackerConfig(box_width_scale=scale))
        reports[scale] = []
        for k in range(1, 6):
            moved = (100.0 + 3 * k, 100.0, 40.0, 100.0)
            obs = _update(tracker, *people.frame([(0, moved)]), FRAME)["red"]
            assert obs.box is not None
            assert obs.visible
            reports[scale].append(obs.box)
        assert tracker.last_detection("red") == moved
    for wide, slim in zip(reports[1.0], reports[0.5], strict=True):
        assert slim[2] == pytest.approx(wide[2] * narrow.box_width_scale)
        assert slim[0] + slim[2] / 2 == pytest.approx(wide[0] + wide[2] / 2)
        assert (slim[1], slim[3]) == pytest.approx((wide[1], wide[3]))
    assert TrackerConfig.ablated("paper").box_width_scale == 1.0
    with pytest.raises(ConfigError, match="box_width_scale"):
        TrackerConfig(box_width_scale=0.0)
