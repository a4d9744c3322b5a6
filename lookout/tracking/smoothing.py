"""Kalman smoothing of an actor's output box (constant velocity on centre and size, filterpy).

Time is in seconds. The process noise is a white acceleration density q (px^2/s^3), given to filterpy's
piecewise white acceleration over each frame interval dt as variance q / dt, so the speed variance added
per second is the same at any rate; at TUNED_FPS it is the 1 px per update the smoother was tuned with.
The measurement noise is one detector box's error variance r (px^2). Boxes closer together than
`independent_s` have correlated errors (the person and the image barely changed), so there a box's
variance is r * independent_s / dt and faster frames add no information per second; a box identical to the
one before it within that time is a repeated frame and adds none at all, and coasting within it moves
nothing: the state moves only on new information or a whole look, and the smoother answers its prediction
in between (a frame repeated three times at three times the rate is smoothed exactly like the one frame).
Farther apart, a frame is one look, as in the tracker's life cycle (recovery.step): the motion noise per
frame is that between looks at TUNED_FPS, as the counts were tuned on the 10 fps take too
(docs/benchmarks.md, Time base: the per-second density there moved group3_2's closed-loop framing error p95
from 1.36x to about 2x of standard's).
"""

from __future__ import annotations

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

from lookout.observations import Box
from lookout.tracking.config import TIME_TOLERANCE_S, TrackerConfig

INITIAL_SPEED_STD = 160.0
"""Prior std (px/s) of a new box's speed and growth: a few box widths a second."""


def _measurement(box: Box) -> np.ndarray:
    x, y, w, h = box
    return np.array([x + w / 2.0, y + h / 2.0, w, h], dtype=np.float64)


def _box(z: np.ndarray) -> Box:
    cx, cy, w, h = (float(v) for v in z[:4])
    w, h = max(w, 1.0), max(h, 1.0)
    return (cx - w / 2.0, cy - h / 2.0, w, h)


class BoxSmoother:
    """Smooths noisy detector boxes of one actor, advanced to each frame's time `t` (seconds)."""

    def __init__(
        self, box: Box, t: float, process_noise: float, measurement_noise: float, independent_s: float
    ) -> None:
        kf = KalmanFilter(dim_x=8, dim_z=4)
        kf.H = np.eye(4, 8)
        kf.P = np.diag([measurement_noise] * 4 + [INITIAL_SPEED_STD**2] * 4)
        kf.x = np.concatenate([_measurement(box), np.zeros(4)])[:, None]
        self._kf = kf
        self._q = process_noise
        self._r = measurement_noise
        self._independent_s = independent_s
        self._state_t = t
        self._last = box
        self.t = t
        """The latest time the smoother was advanced to (its state's time is that of the latest look)."""

    @classmethod
    def from_config(cls, box: Box, t: float, cfg: TrackerConfig) -> BoxSmoother:
        """A smoother starting at `box` at `t` with the tracker config's noise and independence settings."""
        return cls(box, t, cfg.smooth_process_noise, cfg.smooth_measurement_noise, cfg.independent_s)

    @property
    def box(self) -> Box:
        """The smoothed box at time `t`."""
        return self.predicted(self.t)

    def predicted(self, t: float) -> Box:
        """Where the box will be at time `t`, without changing the filter."""
        return _box(_transition(max(t - self._state_t, 0.0)) @ self._kf.x[:, 0])

    def update(self, box: Box, t: float) -> Box:
        """Advance to time `t` and fold in the detector's `box`; returns the smoothed box (a box of a
        time not after the smoother's is ignored, as is the previous box repeated within independent_s:
        the smoother already holds that look)."""
        if t <= self.t:
            return self.box
        repeated = box == self._last and not self._new_look(t)
        self.t, self._last = t, box
        if repeated:
            return self.box
        dt = self._advance(t)
        correlated = max(1.0, self._independent_s / dt)
        self._kf.update(_measurement(box), R=np.eye(4) * (self._r * correlated))
        return self.box

    def warp(self, motion: np.ndarray) -> None:
        """Move the state with the camera (`motion`: 2 x 3 affine from the last frame to this one)."""
        x = self._kf.x[:, 0]
        a, shift = motion[:, :2], motion[:, 2]
        s = float(np.sqrt(abs(np.linalg.det(a))))
        x[0:2] = a @ x[0:2] + shift
        x[4:6] = a @ x[4:6]
        x[2:4] *= s
        x[6:8] *= s

    def coast(self, t: float) -> Box:
        """Advance to time `t` without a measurement, the size held; returns the predicted box."""
        if t > self.t:
            self._kf.x[6:8] = 0.0  # a size trend from a few noisy boxes runs away when extrapolated
            self.t = t
            if self._new_look(t):
                self._advance(t)
        return self.box

    def _new_look(self, t: float) -> bool:
        return t - self._state_t >= self._independent_s - TIME_TOLERANCE_S

    def _advance(self, t: float) -> float:
        dt = t - self._state_t
        # Farther apart than independent_s, a frame is one look: as much motion noise as between looks.
        density = self._q * (min(dt, self._independent_s) / dt) ** 3
        block = Q_discrete_white_noise(dim=2, dt=dt, var=density / dt)
        q = np.zeros((8, 8))
        for k in range(4):
            q[np.ix_([k, k + 4], [k, k + 4])] = block
        self._kf.predict(F=_transition(dt), Q=q)
        self._state_t = t
        return dt


def _transition(dt: float) -> np.ndarray:
    f = np.eye(8)
    f[:4, 4:] = np.eye(4) * dt
    return f
