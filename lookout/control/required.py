"""Required points that glide across behavior changes: a critically damped second-order filter per axis."""

from __future__ import annotations

import math

SETTLE_OMEGA_T = 4.744
"""omega * t at which a critically damped step response reaches 95 %: the glide ends near transition_s."""


class RequiredPointFilter:
    """Follows an actor's required point with position and velocity continuous (no step, no kink)."""

    def __init__(self, point: tuple[float, float]) -> None:
        self._pos = [point[0], point[1]]
        self._vel = [0.0, 0.0]

    @property
    def point(self) -> tuple[float, float]:
        """The filtered required point."""
        return (self._pos[0], self._pos[1])

    @property
    def velocity(self) -> tuple[float, float]:
        """Its velocity in screen fractions per second."""
        return (self._vel[0], self._vel[1])

    def update(
        self,
        target: tuple[float, float],
        transition_s: float,
        dt: float,
        target_velocity: tuple[float, float] = (0.0, 0.0),
    ) -> tuple[float, float]:
        """Advance by `dt` toward `target` (moving at `target_velocity`), settling (95 %) from a step in
        about `transition_s`; a target moving at constant velocity is followed without lag."""
        omega = SETTLE_OMEGA_T / max(transition_s, 1e-3)
        decay = math.exp(-omega * dt)
        for axis in (0, 1):
            # Exact solution of x'' = -2 w x' - w^2 x over dt, x the offset from the moving target.
            x0 = self._pos[axis] - (target[axis] - target_velocity[axis] * dt)
            v0 = self._vel[axis] - target_velocity[axis]
            c = v0 + omega * x0
            self._pos[axis] = target[axis] + (x0 + c * dt) * decay
            self._vel[axis] = target_velocity[axis] + (v0 - omega * c * dt) * decay
        return self.point
