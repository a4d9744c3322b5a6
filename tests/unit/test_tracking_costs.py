"""The cost rules of the tracker on hand-built cases."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from lookout.tracking import costs
from lookout.tracking.config import TrackerConfig

CFG = TrackerConfig(
    tau_overlap=0.95, max_iou_cost=0.7, max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3
)


def test_iou_matrix_values() -> None:
    a = [(0, 0, 10, 10)]
    b = [(0, 0, 10, 10), (5, 0, 10, 10), (20, 20, 5, 5), (0, 0, 0, 0)]
    iou = costs.iou_matrix(a, b)
    assert iou.shape == (1, 4)
    assert iou[0, 0] == pytest.approx(1.0)
    assert iou[0, 1] == pytest.approx(50 / 150)
    assert iou[0, 2] == 0.0
    assert iou[0, 3] == 0.0


def test_appearance_costs_lowest_and_average_of_n_lowest() -> None:
    query = np.array([[1.0, 0.0]])
    angles = np.deg2rad([0.0, 60.0, 90.0, 180.0])
    gallery = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    lowest, avg = costs.appearance_costs(gallery, query, n_lowest=2)
    assert lowest[0] == pytest.approx(0.0, abs=1e-9)
    assert avg[0] == pytest.approx((0.0 + 0.5) / 2)
    _, avg_all = costs.appearance_costs(gallery, query, n_lowest=10)
    assert avg_all[0] == pytest.approx((0.0 + 0.5 + 1.0 + 2.0) / 4)


def test_appearance_costs_with_empty_gallery_are_maximal() -> None:
    lowest, avg = costs.appearance_costs(np.empty((0, 3)), np.eye(3)[:2], 5)
    assert np.all(lowest == 2.0)
    assert np.all(avg == 2.0)


def test_crowded_needs_two_competing_detections() -> None:
    iou_cost = np.array([[0.1, 1.0, 1.0], [0.1, 0.9, 1.0]])
    assert costs.crowded(iou_cost, 0.95).tolist() == [False, True]


def _inputs(
    iou_cost: list[list[float]], min_cost: list[list[float]], avg_cost: list[list[float]], tracked: list[bool]
) -> costs.CostInputs:
    iou = np.array(iou_cost, dtype=float)
    return costs.CostInputs(
        iou,
        np.array(min_cost, float),
        np.array(avg_cost, float),
        np.array(tracked),
        np.zeros(len(tracked), dtype=bool),
        np.ones_like(iou, dtype=bool),
        ~np.array(tracked),
    )


def test_uncrowded_tracked_track_uses_iou_only_and_ignores_appearance() -> None:
    # one detection overlaps; its appearance is bad but must not count nor gate
    c = costs.dynamic_cost(_inputs([[0.2, 1.0]], [[0.9, 0.0]], [[0.9, 0.0]], [True]), CFG)
    assert c[0, 0] == pytest.approx(0.2)
    assert c[0, 1] == costs.INCOMPATIBLE  # IoU gate: no overlap at all


def test_crowded_tracked_track_adds_both_appearance_costs() -> None:
    c = costs.dynamic_cost(_inputs([[0.2, 0.5]], [[0.05, 0.1]], [[0.1, 0.2]], [True]), CFG)
    assert c[0, 0] == pytest.approx(0.2 + 0.05 + 0.1)
    assert c[0, 1] == pytest.approx(0.5 + 0.1 + 0.2)


def test_crowded_gates_on_lowest_and_on_average_appearance() -> None:
    c = costs.dynamic_cost(_inputs([[0.2, 0.3, 0.4]], [[0.26, 0.1, 0.1]], [[0.27, 0.31, 0.2]], [True]), CFG)
    assert c[0, 0] == costs.INCOMPATIBLE  # lowest above max_min_appearance_cost
    assert c[0, 1] == costs.INCOMPATIBLE  # average above max_avg_appearance_cost
    assert c[0, 2] == pytest.approx(0.4 + 0.1 + 0.2)


def test_iou_gate_applies_to_tracked_tracks() -> None:
    c = costs.dynamic_cost(_inputs([[0.71, 0.5]], [[0.0, 0.0]], [[0.0, 0.0]], [True]), CFG)
    assert c[0, 0] == costs.INCOMPATIBLE


def test_lost_track_uses_appearance_alone_without_motion_gating() -> None:
    # the detection is far from where the actor was (IoU cost 1) yet matches on appearance
    c = costs.dynamic_cost(_inputs([[1.0, 1.0]], [[0.05, 0.26]], [[0.1, 0.2]], [False]), CFG)
    assert c[0, 0] == pytest.approx(0.05 + 0.1)
    assert c[0, 1] == costs.INCOMPATIBLE


def test_disallowed_pairs_are_gated() -> None:
    inputs = replace(_inputs([[0.1]], [[0.0]], [[0.0]], [True]), allowed=np.array([[False]]))
    assert costs.dynamic_cost(inputs, CFG)[0, 0] == costs.INCOMPATIBLE


def test_needs_embedding_only_where_appearance_is_used() -> None:
    iou_cost = np.array(
        [
            [0.1, 1.0, 1.0, 1.0],  # tracked, uncrowded: nothing
            [1.0, 0.3, 0.6, 1.0],  # tracked, crowded: detections 1 and 2 (within the IoU gate)
        ]
    )
    allowed = np.ones_like(iou_cost, dtype=bool)
    need = costs.needs_embedding(iou_cost, np.array([True, True]), allowed, CFG)
    assert need.tolist() == [False, True, True, False]
    lost = costs.needs_embedding(iou_cost[:1], np.array([False]), allowed[:1], CFG)
    assert lost.tolist() == [True, True, True, True]


def test_assign_is_globally_optimal_and_drops_gated_pairs() -> None:
    # greedy would give track 0 detection 0 (0.1) and leave track 1 with 0.9; optimal is 0.3 + 0.2
    cost = np.array([[0.1, 0.3], [0.2, 0.9]])
    assert sorted(costs.assign(cost)) == [(0, 1), (1, 0)]
    gated = np.array([[costs.INCOMPATIBLE, 0.4], [costs.INCOMPATIBLE, costs.INCOMPATIBLE]])
    assert costs.assign(gated) == [(0, 1)]
    assert costs.assign(np.empty((2, 0))) == []


def test_optional_isolated_gate_rejects_an_unlike_uncrowded_detection() -> None:
    cfg = TrackerConfig(isolated_max_avg_appearance_cost=0.2)
    inputs = _inputs([[0.2, 1.0]], [[0.15, 0.0]], [[0.25, 0.0]], [True])
    assert costs.dynamic_cost(inputs, cfg)[0, 0] == costs.INCOMPATIBLE
    assert costs.dynamic_cost(inputs, CFG)[0, 0] == pytest.approx(0.2)  # the paper: IoU alone
    need = costs.needs_embedding(inputs.iou_cost, inputs.tracked, inputs.allowed, cfg)
    assert need.tolist() == [True, False]


def test_recovery_continuity_keeps_a_recovery_on_one_candidate() -> None:
    cfg = TrackerConfig(max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3, recovery_continuity=True)
    paper = TrackerConfig(max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3)
    base = _inputs([[0.2, 1.0]], [[0.05, 0.05]], [[0.1, 0.1]], [False])
    rec = replace(base, recovering=np.array([True]))
    assert costs.dynamic_cost(rec, cfg)[0, 0] == pytest.approx(0.15)
    assert costs.dynamic_cost(rec, cfg)[0, 1] == costs.INCOMPATIBLE
    assert costs.dynamic_cost(rec, paper)[0, 1] == pytest.approx(0.15)  # the paper: appearance alone


def test_loose_gates_admit_a_lost_actor_s_drifted_look_only_when_it_is_alone() -> None:
    cfg = TrackerConfig(max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3, loose_recovery_margin=0.05)
    alone = _inputs([[1.0, 1.0]], [[0.28, 0.6]], [[0.33, 0.6]], [False])
    assert costs.dynamic_cost(alone, cfg)[0, 0] == pytest.approx(0.28 + 0.33)
    assert costs.dynamic_cost(alone, CFG)[0, 0] == costs.INCOMPATIBLE  # strict gates only
    beside_a_look_alike = _inputs([[1.0, 1.0]], [[0.28, 0.29]], [[0.33, 0.34]], [False])
    assert (costs.dynamic_cost(beside_a_look_alike, cfg) == costs.INCOMPATIBLE).all()
    strict_and_loose = _inputs([[1.0, 1.0]], [[0.1, 0.29]], [[0.2, 0.34]], [False])
    c = costs.dynamic_cost(strict_and_loose, cfg)
    assert c[0, 0] == pytest.approx(0.3)  # a strict match always passes
    assert c[0, 1] == costs.INCOMPATIBLE


def test_loose_gates_never_apply_to_a_tracked_actor() -> None:
    cfg = TrackerConfig(max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3, loose_recovery_margin=0.05)
    crowded = _inputs([[0.2, 0.5]], [[0.28, 0.6]], [[0.33, 0.6]], [True])
    assert (costs.dynamic_cost(crowded, cfg) == costs.INCOMPATIBLE).all()


def test_staged_assignment_serves_earlier_stages_first() -> None:
    # one shared detection: alone, the Hungarian gives it to row 1 (0.4 < 0.9); staged, row 0 takes it
    cost = np.array([[0.9, costs.INCOMPATIBLE], [0.4, 0.5]])
    assert sorted(costs.assign_in_stages(lambda free: cost, [np.array([True, True])], 2)) == [(0, 0), (1, 1)]
    one = np.array([[0.9], [0.4]])
    assert costs.assign_in_stages(lambda free: one, [np.array([True, True])], 1) == [(1, 0)]
    staged = [np.array([True, False]), np.array([False, True])]
    assert costs.assign_in_stages(lambda free: one, staged, 1) == [(0, 0)]


def test_each_stage_costs_only_the_detections_left() -> None:
    asked: list[list[bool]] = []

    def cost_for(free: np.ndarray) -> np.ndarray:
        asked.append(free.tolist())
        return np.where(free, np.array([[0.1, 0.5, 0.9], [0.2, 0.3, 0.4]]), costs.INCOMPATIBLE)

    pairs = costs.assign_in_stages(cost_for, [np.array([True, False]), np.array([False, True])], 3)
    assert pairs == [(0, 0), (1, 1)]
    assert asked == [[True, True, True], [False, True, True]]


def test_loose_gates_wait_for_a_long_loss_when_asked() -> None:
    cfg = TrackerConfig(max_min_appearance_cost=0.25, max_avg_appearance_cost=0.3, loose_recovery_margin=0.05)
    drifted = _inputs([[1.0]], [[0.28]], [[0.33]], [False])
    short_loss = replace(drifted, loose=np.array([False]))
    assert costs.dynamic_cost(short_loss, cfg)[0, 0] == costs.INCOMPATIBLE
    long_loss = replace(drifted, loose=np.array([True]))
    assert costs.dynamic_cost(long_loss, cfg)[0, 0] == pytest.approx(0.28 + 0.33)
