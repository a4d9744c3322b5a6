"""Closed-loop metrics: how well an actor stayed framed, and how smoothly the camera moved.

Pure functions over per-frame records and gimbal tick samples; the names match `metrics.json` in product.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lookout.control.request import FramingTarget
from lookout.observations import Box, tracked_point

FloatArray = npt.NDArray[np.float64]
MIN_TRANSITION_WINDOW_S = 0.5
"""A transition window lasts the behavior's transition_s, but never less than this."""


@dataclass(frozen=True, slots=True)
class FrameRecord:
    """One simulated frame as the metrics see it; boxes are in crop pixels."""

    t: float
    crop_size: tuple[int, int]
    truth: dict[str, Box | None]
    targets: tuple[FramingTarget, ...]
    camera_deg: tuple[float, float] = (0.0, 0.0)
    behavior_started: bool = False
    transition_s: float = 0.0


@dataclass(frozen=True, slots=True)
class ActorMetrics:
    """Framing of one actor over the frames where it is visible in the world."""

    visible_frames: int
    in_frame_ratio: float
    framed_frames: int
    in_leniency_ratio: float
    framing_error_mean: float
    framing_error_p95: float


@dataclass(frozen=True, slots=True)
class CameraMetrics:
    """Camera angular motion (yaw and pitch together, as a 2-vector magnitude) in deg/s, /s^2, /s^3."""

    speed_rms_dps: float
    speed_max_dps: float
    accel_rms_dps2: float
    accel_max_dps2: float
    jerk_rms_dps3: float
    jerk_max_dps3: float
    transition_peak_accel_dps2: float


def in_frame(point: tuple[float, float]) -> bool:
    """True when a screen-fraction point lies inside the frame."""
    return 0.0 <= point[0] <= 1.0 and 0.0 <= point[1] <= 1.0


def in_leniency(point: tuple[float, float], target: FramingTarget) -> bool:
    """True when the point lies inside the target's leniency ellipse around its required point."""
    rx, ry = target.leniency
    dx = (point[0] - target.at[0]) / rx
    dy = (point[1] - target.at[1]) / ry
    return dx * dx + dy * dy <= 1.0


def framing_error(point: tuple[float, float], target: FramingTarget, crop_size: tuple[int, int]) -> float:
    """Distance from the point to the required point, as a fraction of the frame diagonal."""
    w, h = crop_size
    return math.hypot((point[0] - target.at[0]) * w, (point[1] - target.at[1]) * h) / math.hypot(w, h)


def actor_metrics(records: Sequence[FrameRecord], actor: str) -> ActorMetrics:
    """In-frame ratio over visible frames; leniency ratio and errors over the visible frames framing it."""
    visible = 0
    inside = 0
    errors: list[float] = []
    lenient = 0
    for record in records:
        box = record.truth.get(actor)
        if box is None:
            continue
        visible += 1
        point = tracked_point(box, record.crop_size)
        inside += in_frame(point)
        target = next((tg for tg in record.targets if tg.actor == actor), None)
        if target is None:
            continue
        errors.append(framing_error(point, target, record.crop_size))
        lenient += in_leniency(point, target)
    err = np.asarray(errors, dtype=np.float64)
    return ActorMetrics(
        visible_frames=visible,
        in_frame_ratio=inside / visible if visible else 0.0,
        framed_frames=len(errors),
        in_leniency_ratio=lenient / len(errors) if errors else 0.0,
        framing_error_mean=float(err.mean()) if errors else 0.0,
        framing_error_p95=float(np.percentile(err, 95)) if errors else 0.0,
    )


def derivatives(t: FloatArray, angles: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Speed, acceleration and jerk of (n, k) angle samples by successive finite differences."""
    speed = np.diff(angles, axis=0) / np.diff(t)[:, None]
    ts = 0.5 * (t[1:] + t[:-1])
    accel = np.diff(speed, axis=0) / np.diff(ts)[:, None]
    ta = 0.5 * (ts[1:] + ts[:-1])
    jerk = np.diff(accel, axis=0) / np.diff(ta)[:, None]
    return speed, accel, jerk


def transition_windows(records: Sequence[FrameRecord]) -> list[tuple[float, float]]:
    """(start, end) times of each behavior change after the first behavior."""
    starts = [r for r in records if r.behavior_started]
    return [(r.t, r.t + max(r.transition_s, MIN_TRANSITION_WINDOW_S)) for r in starts[1:]]


def camera_metrics(
    t: Sequence[float],
    yaw_pitch_deg: Sequence[tuple[float, float]],
    windows: Sequence[tuple[float, float]] = (),
) -> CameraMetrics:
    """Motion statistics of the camera from (yaw, pitch) samples at times `t` (any fixed or varying rate)."""
    times = np.asarray(t, dtype=np.float64)
    angles = np.asarray(yaw_pitch_deg, dtype=np.float64).reshape(-1, 2)
    if len(times) < 4:
        return CameraMetrics(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    speed, accel, jerk = derivatives(times, angles)
    sn, an, jn = (np.linalg.norm(x, axis=1) for x in (speed, accel, jerk))
    accel_t = times[1:-1]
    peak = 0.0
    for start, end in windows:
        window = an[(accel_t >= start) & (accel_t <= end)]
        if window.size:
            peak = max(peak, float(window.max()))
    return CameraMetrics(
        speed_rms_dps=_rms(sn),
        speed_max_dps=float(sn.max()),
        accel_rms_dps2=_rms(an),
        accel_max_dps2=float(an.max()),
        jerk_rms_dps3=_rms(jn),
        jerk_max_dps3=float(jn.max()),
        transition_peak_accel_dps2=peak,
    )


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(x * x)))
