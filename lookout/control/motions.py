"""The motion behaviors' speed sources: pan toward a goal, bank from the IMU, and a seeded handheld shake."""

from __future__ import annotations

import math

import numpy as np

from lookout.control.request import PanMotion


def wrap_deg(angle: float) -> float:
    """The angle folded into [-180, 180)."""
    return (angle + 180.0) % 360.0 - 180.0


class PanDriver:
    """Turns the camera by a pan's (yaw, pitch) from where it started, on a trapezoidal speed profile."""

    def __init__(self, motion: PanMotion, start: tuple[float, float], accel_dps2: float, settle_gain: float):
        self.goal = (start[0] + motion.yaw_deg, start[1] + motion.pitch_deg)
        self._speed = motion.speed_dps
        self._accel = accel_dps2
        self._settle_gain = settle_gain

    def speeds(self, current: tuple[float, float]) -> tuple[float, float]:
        """(yaw, pitch) speed in deg/s from the current camera angles; both axes arrive together."""
        ry = wrap_deg(self.goal[0] - current[0])
        rp = self.goal[1] - current[1]
        dist = math.hypot(ry, rp)
        if dist < 1e-3:
            return (0.0, 0.0)
        # Cruise speed, the speed from which we can still stop in `dist`, and a soft final approach.
        speed = min(self._speed, math.sqrt(2.0 * self._accel * dist), self._settle_gain * dist)
        return (speed * ry / dist, speed * rp / dist)


class BankDriver:
    """Roll toward an angle proportional to the smoothed lateral (camera x) IMU acceleration."""

    def __init__(self, smoothing_s: float) -> None:
        self._tau = smoothing_s
        self.lateral_g = 0.0

    def observe(self, acc_x_g: float, dt: float) -> float:
        """Fold in one lateral acceleration sample (g); returns the smoothed value."""
        alpha = dt / (self._tau + dt)
        self.lateral_g += alpha * (acc_x_g - self.lateral_g)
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
