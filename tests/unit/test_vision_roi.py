"""ROI planning: squares around predicted boxes, clamped to the frame, merged when they overlap."""

from __future__ import annotations

from lookout.vision.roi import plan_rois, square_around, touches_inner_edge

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
