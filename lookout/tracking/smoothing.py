"""Kalman smoothing of an actor's output box (constant velocity on centre and size, filterpy)."""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

from lookout.observations import Box


def _measurement(box: Box) -> np.ndarray:
    x, y, w, h = box
    return np.array([x + w / 2.0, y + h / 2.0, w, h], dtype=np.float64)


def _box(z: np.ndarray) -> Box:
    cx, cy, w, h = (float(v) for v in z[:4])
    w, h = max(w, 1.0), max(h, 1.0)
    return (cx - w / 2.0, cy - h / 2.0, w, h)


class BoxSmoother:
    """Smooths noisy detector boxes of one actor; one predict + update per tracker update."""

    def __init__(self, box: Box, process_std: float, measurement_std: float) -> None:
        kf = KalmanFilter(dim_x=8, dim_z=4)
        kf.F = np.eye(8)
        kf.F[:4, 4:] = np.eye(4)
        kf.H = np.eye(4, 8)
        kf.R = np.eye(4) * measurement_std**2
        # Piecewise white acceleration noise per coordinate, dt = one update.
        q = process_std**2
        block = np.array([[0.25, 0.5], [0.5, 1.0]]) * q
        kf.Q = np.zeros((8, 8))
        for k in range(4):
            kf.Q[np.ix_([k, k + 4], [k, k + 4])] = block
        kf.P = np.diag([measurement_std**2] * 4 + [(4.0 * measurement_std) ** 2] * 4)
        kf.x = np.concatenate([_measurement(box), np.zeros(4)])[:, None]
        self._kf = kf

    @property
    def box(self) -> Box:
        """The current smoothed box."""
        return _box(self._kf.x[:, 0])

    def predicted(self, updates: int = 1) -> Box:
        """Where the box will be `updates` updates from now, without changing the filter."""
        x = self._kf.x[:, 0].copy()
        for _ in range(updates):
            x = self._kf.F @ x
        return _box(x)

    def update(self, box: Box) -> Box:
        """Advance one update and fold in the detector's `box`; returns the smoothed box."""
        self._kf.predict()
        self._kf.update(_measurement(box))
        return self.box

    def coast(self) -> Box:
        """Advance one update without a measurement, the size held; returns the predicted box."""
        self._kf.x[6:8] = 0.0  # a size trend from a few noisy boxes runs away when extrapolated
        self._kf.predict()
        return self.box
