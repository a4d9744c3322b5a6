"""The paper's per-frame tracker metrics and the VOT long-term F-score."""

from __future__ import annotations

import math

import pytest

from lookout.bench.metrics import Counts, count, iou, long_term_f, score_frame

SIZE = (200, 100)


def test_iou_of_identical_disjoint_and_half_overlapping_boxes() -> None:
    assert iou((0, 0, 10, 10), (0, 0, 10, 10)) == pytest.approx(1.0)
    assert iou((0, 0, 10, 10), (20, 0, 10, 10)) == 0.0
    assert iou((0, 0, 10, 10), (5, 0, 10, 10)) == pytest.approx(50 / 150)
    assert iou((0, 0, 0, 10), (0, 0, 10, 10)) == 0.0


def test_right_box_is_tp_with_centre_distance() -> None:
    s = score_frame((12, 10, 20, 40), (10, 10, 20, 40), SIZE)
    assert (s.outcome, s.distance) == ("TP", pytest.approx(2.0))
    assert s.overlap == pytest.approx(iou((12, 10, 20, 40), (10, 10, 20, 40)))


def test_wrong_box_while_visible_is_fp() -> None:
    s = score_frame((100, 10, 20, 40), (10, 10, 20, 40), SIZE)
    assert s.outcome == "FP"
    assert s.distance == pytest.approx(90.0)


def test_iou_just_under_half_is_fp() -> None:
    truth = (0, 0, 10, 10)
    answer = (3.4, 0, 10, 10)  # IoU = 6.6 / 13.4 < 0.5
    assert score_frame(answer, truth, SIZE).outcome == "FP"
    assert score_frame((3.3, 0, 10, 10), truth, SIZE).outcome == "TP"


def test_no_box_while_visible_is_mt_measured_from_frame_centre() -> None:
    s = score_frame(None, (10, 10, 20, 40), SIZE)
    assert s.outcome == "MT"
    assert s.distance == pytest.approx(math.hypot(100 - 20, 50 - 30))


def test_no_box_while_hidden_is_tp_at_zero_distance() -> None:
    s = score_frame(None, None, SIZE)
    assert (s.outcome, s.distance) == ("TP", 0.0)


def test_box_while_hidden_is_fp_measured_from_frame_centre() -> None:
    s = score_frame((0, 0, 20, 20), None, SIZE)
    assert s.outcome == "FP"
    assert s.distance == pytest.approx(math.hypot(90, 40))


def test_counts_and_ratios() -> None:
    scores = [
        score_frame(None, None, SIZE),
        score_frame(None, (0, 0, 5, 5), SIZE),
        score_frame((0, 0, 5, 5), None, SIZE),
    ]
    total = count(scores) + Counts(1, 1, 0, 0, 0.0)
    assert (total.frames, total.tp, total.mt, total.fp) == (4, 2, 1, 1)
    ratios = total.ratios()
    assert ratios["TP"] == 0.5
    assert ratios["D"] == pytest.approx(sum(s.distance for s in scores) / 4)


def test_long_term_f_perfect_tracker_scores_one() -> None:
    lt = long_term_f([1.0, 1.0, 0.0], [1.0, 1.0, None], [True, True, False])
    assert (lt.precision, lt.recall, lt.f) == (1.0, 1.0, 1.0)


def test_long_term_f_picks_the_threshold_that_drops_unsure_wrong_boxes() -> None:
    # two good frames reported with high confidence, one hallucination with low confidence
    lt = long_term_f([0.8, 0.8, 0.0], [0.9, 0.9, 0.1], [True, True, False])
    assert lt.threshold == pytest.approx(0.9)
    assert lt.precision == pytest.approx(0.8)
    assert lt.recall == pytest.approx(0.8)
    # at tau = 0.1 precision would be 1.6 / 3 and F lower
    assert lt.f == pytest.approx(0.8)


def test_long_term_f_of_a_silent_tracker_is_zero() -> None:
    assert long_term_f([0.0, 0.0], [None, None], [True, True]).f == 0.0
