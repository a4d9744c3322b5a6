"""The motion behaviors' speed sources: pan toward a goal, bank from the IMU, and a seeded handheld shake."""

from __future__ import annotations

import math

import numpy as np

from lookout.control.request import PanMotion


def wrap_deg(angle: float) -> float:
    """The angle folded into [-180, 180)."""
    return (angle + 180.0) % 360.0 - 180.0


class PanDriver:
    """Turns the camera by a pan's signed (yaw, pitch) from where it started, on a trapezoidal profile.

    The yaw goal is not wrapped: 180 turns right by 180, -270 left by 270 and 360 makes a full turn.
    The camera's yaw is unwrapped from the (possibly wrapped) angles it is given, call by call.
    """

    def __init__(self, motion: PanMotion, start: tuple[float, float], accel_dps2: float, settle_gain: float):
        self._yaw = start[0]  # unwrapped yaw of the camera
        self._seen_yaw = start[0]
        self.goal = (start[0] + motion.yaw_deg, start[1] + motion.pitch_deg)
        self._speed = motion.speed_dps
        self._accel = accel_dps2
        self._settle_gain = settle_gain

    def remaining(self, current: tuple[float, float]) -> tuple[float, float]:
        """(yaw, pitch) still to turn, signed, with the camera at `current` (yaw may be wrapped)."""
        self._yaw += wrap_deg(current[0] - self._seen_yaw)
        self._seen_yaw = current[0]
        return (self.goal[0] - self._yaw, self.goal[1] - current[1])

    def speeds(self, current: tuple[float, float]) -> tuple[float, float]:
        """(yaw, pitch) speed in deg/s from the current camera angles; both axes arrive together."""
        ry, rp = self.remaining(current)
        dist = math.hypot(ry, rp)
        if dist < 1e-3:
            return (0.0, 0.0)
        # Cruise speed, the speed from which we can still stop in `dist`, and a soft final approach.
        speed = min(self._speed, math.sqrt(2.0 * self._accel * dist), self._settle_gain * dist)
        return (speed * ry / dist, speed * rp / dist)


GRAVITY_AXIS = 1
"""Telemetry.acc follows SimpleBGC's axis order (roll, pitch, yaw): index 1 is the pitch axis, the camera's
horizontal (lateral) axis, the one the paper's bank reads."""


def lateral_acceleration(acc: tuple[float, float, float], roll_deg: float, pitch_deg: float) -> float:
    """Acceleration along the camera's horizontal axis (g) with gravity removed using the IMU attitude.

    At rest the IMU reads gravity as (-sin pitch, sin roll cos pitch, cos roll cos pitch) on the roll,
    pitch and yaw axes (the emulator's model); what remains on the pitch axis is the operator's turn.
    """
    roll, pitch = math.radians(roll_deg), math.radians(pitch_deg)
    return acc[GRAVITY_AXIS] - math.sin(roll) * math.cos(pitch)


class BankDriver:
    """Roll toward an angle proportional to the smoothed lateral IMU acceleration (gravity removed)."""

    def __init__(self, smoothing_s: float) -> None:
        self._tau = smoothing_s
        self.lateral_g = 0.0

    def observe(self, lateral_g: float, dt: float) -> float:
        """Fold in one lateral acceleration sample (g, gravity removed); returns the smoothed value."""
        alpha = dt / (self._tau + dt) if dt > 0.0 else 0.0
        self.lateral_g += alpha * (lateral_g - self.lateral_g)
        return self.lateral_g

    def target_roll(self, gain: float, deg_per_g: float, max_deg: float) -> float:
        """The banked roll angle (deg) for the current smoothed acceleration."""
        return max(-max_deg, min(max_deg, gain * deg_per_g * self.lateral_g))


class Shake:
    """A smooth, seeded handheld look: per axis a sum of sines between 0.4 and 2.5 Hz with unit RMS."""

    COMPONENTS = 5

    def __init__(self, seed: int) -> None:
        rng = np.random.default_rng(seed)
        self._freq = rng.uniform(0.4, 2.5, size=(3, self.COMPONENTS))
        self._phase = rng.uniform(0.0, 2.0 * math.pi, size=(3, self.COMPONENTS))
        amp = rng.uniform(0.5, 1.0, size=(3, self.COMPONENTS)) / self._freq  # more slow sway than buzz
        # A sum of sines has mean square sum(a^2) / 2: normalise each axis to unit RMS.
        self._amp = amp / np.sqrt((amp**2).sum(axis=1, keepdims=True) / 2.0)

    def sample(self, t: float) -> tuple[float, float, float]:
        """(yaw, pitch, roll) shake speeds at time `t`, each of unit RMS over time."""
        values = (self._amp * np.sin(2.0 * math.pi * self._freq * t + self._phase)).sum(axis=1)
        return (float(values[0]), float(values[1]), float(values[2]))
