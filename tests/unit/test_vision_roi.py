"""ROI planning: squares around predicted boxes, clamped to the frame, merged when they overlap."""

from __future__ import annotations

import pytest

from lookout.errors import ConfigError
from lookout.settings import VisionSettings
from lookout.vision.roi import (
    CLOSER_THAN_FULL,
    PassBudget,
    Passes,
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
    """F where a frame with `n` ROI passes also gets the full-frame pass."""
    return "".join(
        "F" if budget.choose(size, [Passes(True, n), Passes(False, n)]) == 0 else "." for n in rois
    )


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


def test_budget_always_covers_one_actor_whatever_the_frame_shape() -> None:
    # 352 x 288 frames: full pass 416 x 352 = 146,432 px + one ROI, above a 160,000 px budget
    assert _schedule(PassBudget(160_000, 416, 224), [1] * 5, (352, 288)) == "FFFFF"
    assert _schedule(PassBudget(160_000, 416, 224), [2] * 6, (352, 288)).count("F") < 6


def test_budget_takes_the_first_option_it_can_afford() -> None:
    budget = PassBudget(170_000, 416, 224)
    # full pass with both ROIs 206,848 px, with the closer ROI only 156,672 px, the ROIs only 100,352 px
    options = [Passes(True, 2), Passes(True, 1), Passes(False, 2)]
    chosen = [budget.choose((640, 360), options) for _ in range(8)]
    assert chosen == [1, 1, 1, 0, 1, 1, 1, 0]  # the full pass every frame, the wide ROI every 4th
    pixels = {0: 206_848, 1: 156_672, 2: 100_352}
    assert sum(pixels[k] for k in chosen) <= 8 * 170_000
    cheap = PassBudget(1_000_000, 416, 224)
    assert [cheap.choose((640, 360), options) for _ in range(3)] == [0, 0, 0]


def test_budget_refuses_an_empty_choice() -> None:
    with pytest.raises(ConfigError, match="no detector passes"):
        PassBudget(200_000, 416, 224).choose((640, 360), [])


def test_closest_side_is_where_an_roi_pass_stops_showing_people_larger() -> None:
    budget = PassBudget(200_000, 416, 224)
    # full pass scale 416 / 640 = 0.65; an ROI pass must show people CLOSER_THAN_FULL times larger
    assert budget.closest_side((640, 360)) == pytest.approx(224 / (CLOSER_THAN_FULL * 0.65))
    assert budget.closest_side((352, 288)) < budget.closest_side((640, 360))


def test_merging_stops_at_max_side() -> None:
    boxes = [(300, 150, 20, 40), (310, 152, 20, 40)]
    assert len(plan_rois(boxes, FRAME, 3.0)) == 1
    assert len(plan_rois(boxes, FRAME, 3.0, max_side=125)) == 2


def test_budget_from_settings_and_bad_budgets() -> None:
    assert pass_budget(VisionSettings(detector_budget=0)) is None
    made = pass_budget(VisionSettings(roi_input=160))
    assert made is not None
    assert made.roi_input == 160
    with pytest.raises(ConfigError, match="budget"):
        PassBudget(0, 416, 224)
    with pytest.raises(ConfigError, match="longest_gap"):
        PassBudget(1000, 416, 224, longest_gap=0)
