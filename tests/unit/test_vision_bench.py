"""Figures the vision benchmarks report: IoU, AUC, d' and the stand-in boxes of further actors."""

from __future__ import annotations

import math

import pytest

from lookout.bench.detect import actor_boxes, iou
from lookout.bench.metrics import auc, d_prime


def test_iou_of_known_boxes() -> None:
    assert iou((0, 0, 10, 10), (0, 0, 10, 10)) == 1.0
    assert iou((0, 0, 10, 10), (5, 0, 10, 10)) == pytest.approx(50 / 150)
    assert iou((0, 0, 10, 10), (20, 20, 5, 5)) == 0.0


def test_auc_counts_ordered_pairs_and_half_ties() -> None:
    assert auc([0.9, 0.8], [0.1, 0.2]) == 1.0
    assert auc([0.1], [0.9]) == 0.0
    assert auc([0.5, 0.9], [0.5]) == 0.75
    assert math.isnan(auc([], [0.3]))


def test_d_prime_is_mean_gap_over_pooled_spread() -> None:
    assert d_prime([1.0, 3.0], [-1.0, 1.0]) == pytest.approx(2.0)


def test_further_actors_mirror_the_first() -> None:
    boxes = actor_boxes((10, 20, 30, 40), (640, 360), 3)
    assert boxes == [(10, 20, 30, 40), (600, 20, 30, 40), (10, 300, 30, 40)]
    assert actor_boxes(None, (640, 360), 3) == []
