"""Pinhole geometry between screen fractions and camera angles on one axis."""

from __future__ import annotations

import math


def screen_angle(u: float, half_tangent: float) -> float:
    """Angle (deg) off the optical axis of screen fraction `u` on an axis whose tan(fov/2) is given."""
    return math.degrees(math.atan((u - 0.5) * 2.0 * half_tangent))


def angle_screen(angle_deg: float, half_tangent: float) -> float:
    """The screen fraction of a ray `angle_deg` off the optical axis (inverse of screen_angle)."""
    clamped = max(-89.0, min(89.0, angle_deg))
    return 0.5 + math.tan(math.radians(clamped)) / (2.0 * half_tangent)


def angle_error(augmented: float, required: float, half_tangent: float) -> float:
    """The turn (deg) that brings a point at `augmented` to `required` on the same axis."""
    return screen_angle(augmented, half_tangent) - screen_angle(required, half_tangent)


def rotate_point(
    point: tuple[float, float], turn_deg: tuple[float, float], half_tangents: tuple[float, float]
) -> tuple[float, float]:
    """Where a still world point appears after the camera turns by (yaw, pitch) degrees."""
    return (
        angle_screen(screen_angle(point[0], half_tangents[0]) - turn_deg[0], half_tangents[0]),
        angle_screen(screen_angle(point[1], half_tangents[1]) - turn_deg[1], half_tangents[1]),
    )
