"""Leniency: augmented points from per-axis Kalman filters whose process variance h follows d^LE.

The filter is a 1-D constant-position (random walk) model per axis, in screen fractions: each step the
process variance is Q = h(d^LE) and the measurement variance R is fixed. The paper gives no R; its caps
eta (0.05, 0.01) only limit how much of a noisy tracker update passes if h stays below R, so R is of the
order of one screen fraction squared (OpenCV's default measurement covariance is 1). The default R = 0.5
was picked on the closed-loop harness (tests/unit/control_harness.py) and the uav123 replay
(tests/integration/test_control_uav_replay.py): a larger R is smoother but lags, a smaller one jerks.
To keep the response time in seconds the same at other frame rates, Q is scaled by s = dt * reference_hz
and R by 1 / s (exactly the paper's per-step values at the reference rate, 30 Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import NDArray

from lookout.errors import ConfigError

MIN_RADIUS = 0.005
"""Radii below this (screen fraction) are used as this: the controller never fails on a radius."""


@dataclass(frozen=True, slots=True)
class LeniencyParams:
    """One axis's curve: agnostic gap a, zero error lift v and curve profile q."""

    a: float
    v: float
    q: float


def params_from_radius(r: float) -> LeniencyParams:
    """The paper's mapping from a leniency radius (screen fraction) to (a, v, q)."""
    if not r > 0.0:
        raise ConfigError(f"leniency radius must be positive, got {r}")
    return LeniencyParams(a=1.2 * r - 0.005, v=42.0 * (r - 0.5) ** 8, q=20.0 / (r + 0.01))


def leniency_gain(d: float, p: LeniencyParams) -> float:
    """clamp(0, 1, exp(q (d - a)) + v): the fraction of eta used as process variance."""
    exponent = min(p.q * (d - p.a), 50.0)  # beyond e^50 the clamp gives 1 anyway
    return min(1.0, max(0.0, math.exp(exponent) + p.v))


def process_variance(d: float, p: LeniencyParams, eta: float) -> float:
    """h = eta * clamp(0, 1, exp(q (d - a)) + v) for one axis."""
    return eta * leniency_gain(d, p)


class LeniencyFilter:
    """An actor's augmented point: two 1-D Kalman filters (x, y) on its tracked point."""

    def __init__(
        self,
        point: tuple[float, float],
        radii: tuple[float, float],
        eta: tuple[float, float],
        measurement_variance: float = 0.5,
        reference_hz: float = 30.0,
    ) -> None:
        self._eta = eta
        self._r0 = measurement_variance
        self._reference_hz = reference_hz
        self.set_radii(radii)
        self._filters = (self._make(point[0]), self._make(point[1]))
        self.h: tuple[float, float] = (0.0, 0.0)

    @property
    def point(self) -> tuple[float, float]:
        """The augmented point p^A in screen fractions."""
        return (float(self._filters[0].x[0, 0]), float(self._filters[1].x[0, 0]))

    def set_radii(self, radii: tuple[float, float]) -> None:
        """Use the leniency radii of the behavior now running (each at least MIN_RADIUS)."""
        rx, ry = (r if r >= MIN_RADIUS else MIN_RADIUS for r in radii)  # also maps NaN to the minimum
        self._params = (params_from_radius(rx), params_from_radius(ry))

    def reset(self, point: tuple[float, float]) -> None:
        """Start over at `point` (after the actor's weight has faded to zero)."""
        self._filters = (self._make(point[0]), self._make(point[1]))

    def move_to(self, point: tuple[float, float]) -> None:
        """Carry the augmented point to `point` keeping its variance (the camera turned under it)."""
        for axis in (0, 1):
            self._filters[axis].x = np.array([[point[axis]]])

    def update(self, tracked: tuple[float, float], dt: float) -> tuple[float, float]:
        """Fold in tracked point p^T; h comes from d^LE = |p^T - p^A(previous)| per axis."""
        scale = max(dt, 1e-6) * self._reference_hz
        hs = []
        for axis in (0, 1):
            kf = self._filters[axis]
            d = abs(tracked[axis] - float(kf.x[0, 0]))
            h = process_variance(d, self._params[axis], self._eta[axis])
            kf.Q = np.array([[h * scale]])
            kf.R = np.array([[self._r0 / scale]])
            kf.predict()
            kf.update(np.array([[tracked[axis]]]))
            hs.append(h)
        self.h = (hs[0], hs[1])
        return self.point

    def _make(self, value: float) -> KalmanFilter:
        kf = KalmanFilter(dim_x=1, dim_z=1)
        kf.x = np.array([[value]])
        kf.F = np.array([[1.0]])
        kf.H = np.array([[1.0]])
        kf.P = np.array([[self._r0 * 1e-3]])  # start confident: the first frames must not jump
        kf.R = np.array([[self._r0]])
        return kf


@dataclass(frozen=True, slots=True)
class LeniencyCurves:
    """The paper's leniency figure: gain clamp(...) (the factor on eta) against d for several radii."""

    d: NDArray[np.float64]
    radii: tuple[float, ...]
    gain: NDArray[np.float64]  # shape (len(radii), len(d))


def leniency_curves(
    radii: tuple[float, ...] = (0.05, 0.1, 0.2, 0.3, 0.4), d_max: float = 0.5, samples: int = 201
) -> LeniencyCurves:
    """Sample each radius's curve over d in [0, d_max] (screen fractions) for plotting."""
    d = np.linspace(0.0, d_max, samples)
    gain = np.array([[leniency_gain(float(di), params_from_radius(r)) for di in d] for r in radii])
    return LeniencyCurves(d=d, radii=tuple(radii), gain=gain)
