"""Region-of-interest planning: square crops around predicted actor boxes, for closer detector passes."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from lookout.errors import ConfigError
from lookout.observations import Box
from lookout.settings import VisionSettings

ROI_SCALE = 1.5
"""A crop is this many box heights (or widths, when wider) on a side (chosen by `lookout bench detect`)."""

MIN_ROI_SIDE = 64.0
MERGE_OVERLAP = 0.5
"""Two crops whose intersection covers this fraction of the smaller one may become one crop ..."""
MERGE_MAX_GROWTH = 1.25
"""... if their bounding square is at most this much wider than the larger (else people shrink in it)."""
CLOSER_THAN_FULL = 1.25
"""On a short budget an ROI pass keeps its place beside the full-frame pass only if it shows people more
than this many times larger than the full-frame pass does."""


def square_around(box: Box, frame_size: tuple[int, int], scale: float = ROI_SCALE) -> Box:
    """The square crop `scale` box sizes wide centred on `box`, shifted to lie inside the frame."""
    x, y, w, h = box
    cx, cy = x + w / 2.0, y + h / 2.0
    return _square_at(cx, cy, max(w, h, 1.0) * scale, frame_size)


def plan_rois(
    boxes: Sequence[Box], frame_size: tuple[int, int], scale: float = ROI_SCALE, max_side: float | None = None
) -> list[Box]:
    """One square crop per predicted box; two that nearly coincide are merged into their bounding square
    (unless it would be wider than `max_side`)."""
    rois = [square_around(b, frame_size, scale) for b in boxes if b[2] > 0 and b[3] > 0]
    merged = True
    while merged:
        merged = False
        for i in range(len(rois)):
            for j in range(i + 1, len(rois)):
                union = _bounding_square(rois[i], rois[j], frame_size)
                larger = max(rois[i][2], rois[j][2])
                if (
                    _overlap_of_smaller(rois[i], rois[j]) >= MERGE_OVERLAP
                    and union[2] <= MERGE_MAX_GROWTH * larger
                    and (max_side is None or union[2] <= max_side)
                ):
                    rois[i] = union
                    del rois[j]
                    merged = True
                    break
            if merged:
                break
    return rois


def touches_inner_edge(box: Box, roi: Box, frame_size: tuple[int, int], margin: float) -> bool:
    """True when `box` comes within `margin` of an edge of `roi` that is not a frame edge (a cut-off box)."""
    x, y, w, h = box
    rx, ry, rw, rh = roi
    fw, fh = frame_size
    return bool(
        (rx > 0 and x <= rx + margin)
        or (ry > 0 and y <= ry + margin)
        or (rx + rw < fw and x + w >= rx + rw - margin)
        or (ry + rh < fh and y + h >= ry + rh - margin)
    )


def _square_at(cx: float, cy: float, side: float, frame_size: tuple[int, int]) -> Box:
    fw, fh = frame_size
    side = min(max(side, MIN_ROI_SIDE), float(min(fw, fh)))
    x0 = min(max(cx - side / 2.0, 0.0), fw - side)
    y0 = min(max(cy - side / 2.0, 0.0), fh - side)
    return (round(x0), round(y0), round(side), round(side))


def _overlap_of_smaller(a: Box, b: Box) -> float:
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    smaller = min(a[2] * a[3], b[2] * b[3])
    return ix * iy / smaller if smaller > 0 else 0.0


def _bounding_square(a: Box, b: Box, frame_size: tuple[int, int]) -> Box:
    x0, y0 = min(a[0], b[0]), min(a[1], b[1])
    x1, y1 = max(a[0] + a[2], b[0] + b[2]), max(a[1] + a[3], b[1] + b[3])
    return _square_at((x0 + x1) / 2.0, (y0 + y1) / 2.0, max(x1 - x0, y1 - y0), frame_size)


def full_frame_pixels(frame_size: tuple[int, int], input_size: int, stride: int = 32) -> int:
    """Network-input pixels of a full-frame pass: the frame letterboxed to `input_size` on its long
    side, each side rounded up to the stride (as the detector does)."""
    fw, fh = frame_size
    scale = input_size / max(fw, fh, 1)
    w, h = (max(1, round(v * scale)) for v in (fw, fh))
    return math.ceil(w / stride) * stride * math.ceil(h / stride) * stride


class Passes(NamedTuple):
    """One way to run the detector on a frame: the full-frame pass or not, and how many ROI passes."""

    full_frame: bool
    rois: int


class PassBudget:
    """Chooses each frame's detector passes within an average load, in network-input pixels per frame.

    The caller offers its options most wanted first; the last (the ROI passes alone, which find the
    enrolled actors) is always allowed, and the others when the budget saved so far covers them. The
    full-frame pass runs at least every `longest_gap` frames whatever the load. Unused budget is saved
    up to one full-frame pass, so the passes never come in bursts. A frame's budget is never less than
    its full-frame pass plus one ROI pass: one actor always gets both.
    """

    def __init__(self, pixels_per_frame: int, full_input: int, roi_input: int, longest_gap: int = 8) -> None:
        if pixels_per_frame <= 0:
            raise ConfigError(f"detector pixel budget must be positive, got {pixels_per_frame}")
        if longest_gap < 1:
            raise ConfigError(f"longest_gap must be at least 1, got {longest_gap}")
        self.pixels_per_frame = pixels_per_frame
        self.full_input = full_input
        self.roi_input = roi_input
        self.longest_gap = longest_gap
        self._saved = 0.0
        self._gap = 0

    def choose(self, frame_size: tuple[int, int], options: Sequence[Passes]) -> int:
        """Which of `options` (most wanted first) this frame runs: the first the saved budget covers,
        else the last, which is always allowed; the cheapest with the full-frame pass when
        `longest_gap` frames have gone without one. Counts the frame."""
        if not options:
            raise ConfigError("no detector passes to choose from")
        full = float(full_frame_pixels(frame_size, self.full_input))

        def cost(o: Passes) -> float:
            return o.full_frame * full + o.rois * self.roi_input**2

        fallback = len(options) - 1
        per_frame = max(self.pixels_per_frame, full + self.roi_input**2)
        base = min(max(self._saved + per_frame - cost(options[fallback]), -full), full)
        self._gap += 1
        extras = [cost(o) - cost(options[fallback]) for o in options]
        chosen = next((k for k in range(fallback) if base >= extras[k]), fallback)
        if not options[chosen].full_frame and self._gap >= self.longest_gap:
            with_full = [k for k, o in enumerate(options) if o.full_frame]
            chosen = min(with_full, key=lambda k: extras[k], default=chosen)
        self._saved = max(base - extras[chosen], -full)
        if options[chosen].full_frame:
            self._gap = 0
        return chosen

    def closest_side(self, frame_size: tuple[int, int]) -> float:
        """The side below which an ROI pass shows people CLOSER_THAN_FULL times larger than the full-frame
        pass does."""
        full_scale = self.full_input / max(frame_size[0], frame_size[1], 1)
        return self.roi_input / (CLOSER_THAN_FULL * full_scale)


def pass_budget(vision: VisionSettings) -> PassBudget | None:
    """The full-frame pass's schedule within the settings' detector budget (None: every frame)."""
    if not vision.detector_budget:
        return None
    return PassBudget(vision.detector_budget, vision.detector_input, vision.roi_input)
