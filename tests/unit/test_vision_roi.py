"""ROI planning: squares around predicted boxes, clamped to the frame, merged when they overlap."""

from __future__ import annotations

import pytest

from lookout.errors import ConfigError
from lookout.settings import VisionSettings
from lookout.vision.roi import (
    PassBudget,
    full_frame_pixels,
    pass_budget,
    plan_rois,
    square_around,
    touches_inner_edge,
)

FRAME = (640, 360)


def test_square_is_three_box_heights_centred_on_the_box() -> None:
    assert square_around((300, 150, 20, 40), FRAME, 3.0) == (250, 110, 120, 120)


def test_square_is_shifted_inside_the_frame_and_capped_at_its_short_side() -> None:
    x, y, w, h = square_around((0, 300, 20, 50), FRAME, 3.0)
    assert (x, w, h) == (0, 150, 150)
    assert y + h == 360
    assert square_around((100, 0, 100, 300), FRAME, 3.0) == (0, 0, 360, 360)


def test_overlapping_rois_merge_and_distant_ones_do_not() -> None:
    near = plan_rois([(300, 150, 20, 40), (310, 152, 20, 40)], FRAME, 3.0)
    assert len(near) == 1
    x, _y, w, h = near[0]
    assert x <= 250
    assert x + w >= 380
    assert w == h
    far = plan_rois([(50, 150, 20, 40), (500, 150, 20, 40)], FRAME, 3.0)
    assert len(far) == 2
    half_overlap = plan_rois([(300, 150, 20, 40), (360, 150, 20, 40)], FRAME, 3.0)
    assert len(half_overlap) == 2  # one square over both would shrink the people in it


def test_degenerate_boxes_get_no_roi() -> None:
    assert plan_rois([(10, 10, 0, 20)], FRAME) == []


def test_inner_edges_cut_boxes_but_frame_edges_do_not() -> None:
    roi = (100, 0, 120, 120)
    assert touches_inner_edge((100, 30, 20, 40), roi, FRAME, 2)  # cut at the ROI's left edge
    assert not touches_inner_edge((130, 0, 20, 40), roi, FRAME, 2)  # top edge is the frame's
    assert not touches_inner_edge((130, 30, 20, 40), roi, FRAME, 2)


def test_full_frame_pixels_follow_the_detector_letterbox() -> None:
    assert full_frame_pixels((640, 360), 416) == 416 * 256  # 234 rounded up to the stride
    assert full_frame_pixels((352, 288), 416) == 416 * 352
    assert full_frame_pixels((360, 640), 416) == 256 * 416


def _schedule(budget: PassBudget, rois: list[int], size: tuple[int, int] = (640, 360)) -> str:
    return "".join("F" if budget.full_frame(size, n) else "." for n in rois)


def test_budget_runs_the_full_frame_pass_every_frame_when_it_fits() -> None:
    budget = PassBudget(200_000, 416, 224)  # full 106,496 px + one ROI 50,176 px
    assert _schedule(budget, [1] * 6) == "FFFFFF"
    assert _schedule(PassBudget(200_000, 416, 224), [0] * 3) == "FFF"  # nobody enrolled


def test_budget_spaces_the_full_frame_pass_out_while_roi_passes_use_it() -> None:
    budget = PassBudget(200_000, 416, 224)  # three ROIs leave 49,472 px a frame
    schedule = _schedule(budget, [3] * 12)
    assert schedule == "..F..F..F..F"
    assert schedule.count("F") * 106_496 + 12 * 3 * 50_176 <= 12 * 200_000


def test_budget_saves_no_more_than_one_full_frame_pass() -> None:
    budget = PassBudget(200_000, 416, 224)
    assert _schedule(budget, [0] * 5) == "FFFFF"  # idle frames do not pile up credit...
    assert _schedule(budget, [3] * 3)[:2] != "FF"  # ...so a busy stretch does not start with a burst


def test_budget_runs_the_full_frame_pass_at_least_every_longest_gap_frames() -> None:
    budget = PassBudget(100_000, 416, 224, longest_gap=4)  # three ROIs alone exceed the budget
    assert _schedule(budget, [3] * 8) == "...F...F"


def test_budget_from_settings_and_bad_budgets() -> None:
    assert pass_budget(VisionSettings(detector_budget=0)) is None
    made = pass_budget(VisionSettings(roi_input=160))
    assert made is not None
    assert made.roi_input == 160
    with pytest.raises(ConfigError, match="budget"):
        PassBudget(0, 416, 224)
    with pytest.raises(ConfigError, match="longest_gap"):
        PassBudget(1000, 416, 224, longest_gap=0)
