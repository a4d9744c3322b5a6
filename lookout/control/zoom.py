"""Zoom: S_z maps the script's star-camera fractions into guide-camera space, and automatic zoom by size.

One frame of reference (docs/scripts.md): every screen quantity a script gives (required points `at`,
leniency radii, landing zones, actor-size bounds, path points) is a fraction of the star camera's frame
at the behavior's zoom, as the editor's 16:9 pad shows it. The controller and the overlay map them into
the guide camera's frame with S_z; cues judge observations re-expressed in the star frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Protocol

from lookout.control.config import CameraIntrinsics
from lookout.observations import Box, FrameObservation

Point = tuple[float, float]


class Zoomed(Protocol):
    """Anything that knows the zoom scale S_z in use (the controller)."""

    scale: Point


def nearest_level(zoom: float, levels: Sequence[float]) -> float:
    """The attainable zoom level closest to `zoom` (the hardware has only these)."""
    return min(levels, key=lambda level: abs(level - zoom))


def zoom_scale(
    guide: CameraIntrinsics,
    star: CameraIntrinsics,
    zoom: float,
    guide_frame: tuple[int, int] | None = None,
    star_frame: tuple[int, int] | None = None,
) -> Point:
    """(s_x, s_y): the star camera's frame at `zoom` as a centred fraction of the guide camera's frame."""
    gx, gy = guide.half_tangents(1.0, guide_frame)
    sx, sy = star.half_tangents(zoom, star_frame if star_frame is not None else guide_frame)
    return (sx / gx, sy / gy)


def scale_point(point: Point, scale: Point) -> Point:
    """S_z p about the image centre: a star-frame fraction as a guide-frame fraction."""
    return (0.5 + scale[0] * (point[0] - 0.5), 0.5 + scale[1] * (point[1] - 0.5))


def scale_radii(radii: Point, scale: Point) -> Point:
    """Leniency radii (or any extents) in star fractions as guide fractions."""
    return (radii[0] * scale[0], radii[1] * scale[1])


def star_box(box: Box, frame_size: tuple[int, int], scale: Point) -> Box:
    """A guide-frame pixel box as pixels of a star frame drawn at the same size (inverse of S_z)."""
    w, h = frame_size
    x, y, bw, bh = box
    cx, cy = w / 2.0, h / 2.0
    return (cx + (x - cx) / scale[0], cy + (y - cy) / scale[1], bw / scale[0], bh / scale[1])


def star_view(observation: FrameObservation, scale: Point) -> FrameObservation:
    """The observation as the star camera frames it: what cues on screen positions and sizes judge."""
    if scale == (1.0, 1.0):
        return observation
    actors = {
        a: o if o.box is None else replace(o, box=star_box(o.box, observation.frame_size, scale))
        for a, o in observation.actors.items()
    }
    return replace(observation, actors=actors)


def star_frame(zoomed: Zoomed) -> Callable[[FrameObservation], FrameObservation]:
    """The cues' frame of reference: each observation in the star camera's frame at `zoomed`'s scale now."""
    return lambda observation: star_view(observation, zoomed.scale)


class AutoZoom:
    """Picks the zoom level keeping the framed actors' height nearest a target height in the star frame.

    The tallest framed actor counts (so all stay inside). A level change needs a clear gain (`margin`, in
    |log(height / target)|) held for `dwell_s`; one making that actor taller than the frame is left at once.
    """

    def __init__(self, levels: Sequence[float], dwell_s: float = 1.0, margin: float = 0.15) -> None:
        self.levels = tuple(sorted(levels))
        self.level = self.levels[0]
        self._dwell = dwell_s
        self._margin = margin
        self._candidate: float | None = None
        self._since = 0.0

    def reset(self, level: float) -> None:
        """Start from `level` (a behavior's first instant)."""
        self.level = level
        self._candidate = None

    def update(
        self, t: float, heights: Sequence[float], target: float, scale_y: Callable[[float], float]
    ) -> float:
        """The level for now from the framed actors' guide-frame height fractions (none seen: keep)."""
        if not heights:
            self._candidate = None
            return self.level
        tallest = max(heights)

        def cost(level: float) -> float:
            return abs(math.log(tallest / scale_y(level) / target))

        best = min(self.levels, key=cost)
        too_tall = tallest / scale_y(self.level) > 1.0
        if best == self.level or not (too_tall or cost(self.level) - cost(best) > self._margin):
            self._candidate = None
            return self.level
        if too_tall:
            self.level, self._candidate = best, None
            return self.level
        if self._candidate != best:
            self._candidate, self._since = best, t
        elif t - self._since >= self._dwell:
            self.level, self._candidate = best, None
        return self.level
