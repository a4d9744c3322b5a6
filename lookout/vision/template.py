"""Finds an actor by its last look (normalised cross-correlation) where the detector missed it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from lookout.observations import Box
from lookout.vision.base import Frame

MIN_SIDE = 6
"""Templates smaller than this many pixels on a side say too little to be matched."""
MIN_CONTRAST = 4.0
"""A template whose grey levels vary less than this (standard deviation) has no texture to match."""


@dataclass(frozen=True, slots=True)
class _Template:
    patch: np.ndarray
    box: Box


class TemplateLocator:
    """Remembers each actor's grey patch at its last detection and finds it again near a predicted box.

    A match counts only when its correlation reaches `min_score` (0.6 measured best with 0.5 on the shared
    footage, docs/benchmarks.md); the found box keeps the template's size, centred on the best match inside
    the predicted box widened by `search` of its size per side.
    """

    def __init__(self, min_score: float = 0.6, search: float = 0.5, width_fraction: float = 0.7) -> None:
        self.min_score = min_score
        self.search = search
        self.width_fraction = width_fraction
        self._templates: dict[str, _Template] = {}

    def remember(self, frame: Frame, actor: str, box: Box) -> None:
        """Store the look of `actor` inside `box` (its central width, where the background is least)."""
        x0, y0, x1, y1 = self._inner(box, frame.shape)
        patch = _grey(frame[y0:y1, x0:x1])
        if x1 - x0 < MIN_SIDE or y1 - y0 < MIN_SIDE or float(patch.std()) < MIN_CONTRAST:
            self._templates.pop(actor, None)
            return
        self._templates[actor] = _Template(patch.copy(), box)

    def forget(self, actor: str) -> None:
        """Drop the look of `actor` (it was lost: its last look may be of whatever hid it)."""
        self._templates.pop(actor, None)

    def locate(self, frame: Frame, actor: str, predicted: Box) -> Box | None:
        """The box where `actor`'s look best matches near `predicted`, or None below min_score."""
        template = self._templates.get(actor)
        if template is None:
            return None
        th, tw = template.patch.shape
        x, y, w, h = predicted
        cx, cy = x + w / 2.0, y + h / 2.0
        half_w = tw / 2.0 + self.search * w
        half_h = th / 2.0 + self.search * h
        fh, fw = frame.shape[:2]
        sx0, sy0 = max(0, int(cx - half_w)), max(0, int(cy - half_h))
        sx1, sy1 = min(fw, int(np.ceil(cx + half_w))), min(fh, int(np.ceil(cy + half_h)))
        if sx1 - sx0 < tw or sy1 - sy0 < th:
            return None
        window = _grey(frame[sy0:sy1, sx0:sx1])  # only the pixels searched are converted
        scores = cv2.matchTemplate(window, template.patch, cv2.TM_CCOEFF_NORMED)
        _, best, _, (bx, by) = cv2.minMaxLoc(scores)
        if not np.isfinite(best) or best < self.min_score:
            return None
        mx, my = sx0 + bx + tw / 2.0, sy0 + by + th / 2.0
        _, _, bw, bh = template.box
        return (mx - bw / 2.0, my - bh / 2.0, bw, bh)

    def finder(self, frame: Frame) -> Callable[[str, Box], Box | None]:
        """`locate` bound to `frame`: what the tracker's update takes as its LocateFn."""
        return lambda actor, predicted: self.locate(frame, actor, predicted)

    def _inner(self, box: Box, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
        x, y, w, h = box
        cx, inner = x + w / 2.0, w * self.width_fraction
        fh, fw = shape[:2]
        x0, x1 = int(max(0.0, cx - inner / 2.0)), int(min(float(fw), cx + inner / 2.0))
        y0, y1 = int(max(0.0, y)), int(min(float(fh), y + h))
        return x0, y0, x1, y1


def _grey(pixels: Frame) -> np.ndarray:
    if pixels.size == 0:
        return np.zeros(pixels.shape[:2], np.uint8)
    return np.asarray(cv2.cvtColor(np.ascontiguousarray(pixels), cv2.COLOR_BGR2GRAY))
