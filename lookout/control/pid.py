"""PID per axis on the angle error (deg), producing a camera-frame speed (deg/s)."""

from __future__ import annotations

import math

from lookout.control.config import PidGains


class Pid:
    """PID with a low-passed derivative and clamped, conditional integration (anti-windup)."""

    def __init__(self, gains: PidGains) -> None:
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        """Forget the integral and the derivative history (bumpless restart)."""
        self._integral = 0.0
        self._derivative = 0.0
        self._last_error: float | None = None

    def update(self, error: float, dt: float, output_limit: float) -> float:
        """Speed (deg/s) for angle `error` (deg) after `dt` seconds; never more than `output_limit`."""
        g = self.gains
        if self._last_error is not None and dt > 0.0:
            raw = (error - self._last_error) / dt
            alpha = dt / (g.derivative_tau_s + dt)
            self._derivative += alpha * (raw - self._derivative)
        self._last_error = error
        p_term = g.kp * error
        d_term = g.kd * self._derivative
        candidate = self._integral + g.ki * error * dt
        i_limit = g.integral_limit_dps
        candidate = max(-i_limit, min(i_limit, candidate))
        unclamped = p_term + candidate + d_term
        # Integrate only while the output is not saturated in the integral's direction.
        if abs(unclamped) <= output_limit or (unclamped > 0.0) != (error > 0.0):
            self._integral = candidate
        out = p_term + self._integral + d_term
        if not math.isfinite(out):
            self.reset()
            return math.nan  # min/max below would turn NaN into full speed; let the caller see it
        return max(-output_limit, min(output_limit, out))
