"""Speed clamp, acceleration (slew) limit and soft joint stops for one gimbal axis."""

from __future__ import annotations

from lookout.control.config import AxisLimits


def clamp_speed(speed: float, limits: AxisLimits) -> float:
    """The speed clamped to +-max_speed_dps."""
    return max(-limits.max_speed_dps, min(limits.max_speed_dps, speed))


def slew(speed: float, previous: float, limits: AxisLimits, dt: float) -> float:
    """The speed moved from `previous` toward `speed` by at most max_accel_dps2 * dt."""
    step = limits.max_accel_dps2 * dt
    return max(previous - step, min(previous + step, speed))


def joint_soft_stop(speed: float, joint_deg: float | None, limits: AxisLimits) -> float:
    """Speed toward a joint limit scaled down linearly to zero across the soft zone; away is free."""
    if joint_deg is None or limits.joint_range_deg is None:
        return speed
    low, high = limits.joint_range_deg
    if speed > 0.0:
        room = high - joint_deg
    elif speed < 0.0:
        room = joint_deg - low
    else:
        return 0.0
    return speed * max(0.0, min(1.0, room / limits.soft_zone_deg))
