"""Zoom scaling S_z: required points placed for the star camera, moved into guide camera space."""

from __future__ import annotations

from collections.abc import Sequence

from lookout.control.config import CameraIntrinsics


def nearest_level(zoom: float, levels: Sequence[float]) -> float:
    """The attainable zoom level closest to `zoom` (the hardware has only these)."""
    return min(levels, key=lambda level: abs(level - zoom))


def zoom_scale(
    guide: CameraIntrinsics,
    star: CameraIntrinsics,
    zoom: float,
    guide_frame: tuple[int, int] | None = None,
    star_frame: tuple[int, int] | None = None,
) -> tuple[float, float]:
    """(s_x, s_y): the star camera's frame at `zoom` as a centred fraction of the guide camera's frame."""
    gx, gy = guide.half_tangents(1.0, guide_frame)
    sx, sy = star.half_tangents(zoom, star_frame if star_frame is not None else guide_frame)
    return (sx / gx, sy / gy)


def scale_point(point: tuple[float, float], scale: tuple[float, float]) -> tuple[float, float]:
    """S_z p about the image centre."""
    return (0.5 + scale[0] * (point[0] - 0.5), 0.5 + scale[1] * (point[1] - 0.5))
