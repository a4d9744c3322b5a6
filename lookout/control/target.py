"""The framing target smoothed outside the camera's loop: a critically damped tracking filter per axis."""

from __future__ import annotations

Point = tuple[float, float]


class TargetFilter:
    """The framing error (deg, camera frame) with its target smoothed and the camera's own turn passed
    through at once.

    The target (the world direction the tracked points ask for) goes through a critically damped tracking
    filter, omega = 1 / (2 smoothing_s): it passes tracker noise like a first-order low-pass of that time
    constant but follows a target moving at constant speed without lag. It sits outside the camera's loop:
    a low-pass on the speed there lags the camera's answer to its own motion, and the PID overshoots (the
    position loop's damping falls to about 0.45 at 0.5 s).
    """

    def __init__(self, smoothing_s: float) -> None:
        self._omega = 0.5 / smoothing_s
        self.reset()

    def reset(self) -> None:
        """Forget the target: the next update starts at the error it is given."""
        self.error: Point | None = None
        self.rate: Point = (0.0, 0.0)  # the smoothed target's world angular speed (deg/s)

    def update(self, error_deg: Point, turn: Point, dt: float, trust: float) -> Point:
        """Fold in the error T^c asks for now, after the camera turned by `turn` (deg) over `dt` (s); the
        filter trusts it as far as the weights do (`trust` in [0, 1]), so an actor ramping in moves the
        target gradually."""
        if self.error is None:
            self.error, self.rate = error_deg, (0.0, 0.0)
            return error_deg
        w = self._omega
        k_pos, k_rate = min(1.0, 2.0 * w * dt) * trust, w * w * dt * trust
        out, rates = [], []
        for e, held, turned, rate in zip(error_deg, self.error, turn, self.rate, strict=True):
            # The camera turned by `turned` since; the target moved on at its filtered rate.
            predicted = held - turned + rate * dt
            innovation = e - predicted
            out.append(predicted + k_pos * innovation)
            rates.append(rate + k_rate * innovation)
        self.error, self.rate = (out[0], out[1]), (rates[0], rates[1])
        return self.error
