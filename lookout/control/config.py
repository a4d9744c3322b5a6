"""Controller configuration: camera intrinsics, PID gains, time constants and limits, with defaults."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Ablation = Literal["none", "standard", "binary-weights"]
"""`standard`: raw tracker points straight to the PID (no leniency, binary weights, no filters, no fading,
no acceleration limit); `binary-weights`: the full controller with weights that jump between 0 and 1."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


GUIDE_FRAME = (1280, 720)
"""The paper's guide camera frame (90 deg horizontal field of view at 1280x720, 60 Hz)."""


class CameraIntrinsics(_Frozen):
    """A pinhole camera's fields of view at zoom 1.0, in degrees; with no vertical one, square pixels give
    it from the frame's aspect ratio (the camera's own frame size where one is known)."""

    hfov_deg: float = Field(90.0, gt=0.0, lt=180.0)
    vfov_deg: float | None = Field(None, gt=0.0, lt=180.0)

    @classmethod
    def from_focal(cls, focal_px: float, width_px: int) -> CameraIntrinsics:
        """A camera with focal length `focal_px` at frame width `width_px` (square pixels)."""
        return cls(hfov_deg=math.degrees(2.0 * math.atan(width_px / 2.0 / focal_px)))

    def half_tangents(
        self, zoom: float = 1.0, frame_size: tuple[int, int] | None = None
    ) -> tuple[float, float]:
        """tan(fov / 2) per axis at sensor zoom `zoom` for frames of `frame_size` (w, h)."""
        tx = math.tan(math.radians(self.hfov_deg) / 2.0)
        if self.vfov_deg is not None:
            ty = math.tan(math.radians(self.vfov_deg) / 2.0)
        else:
            w, h = frame_size if frame_size is not None and frame_size[0] > 0 else GUIDE_FRAME
            ty = tx * h / w
        return (tx / zoom, ty / zoom)


class PidGains(_Frozen):
    """One axis: angle error (deg) to camera-frame speed (deg/s)."""

    kp: float = Field(2.5, ge=0.0)  # 1/s; kp * dt stays <= 0.25 at 10 Hz with one frame of delay
    ki: float = Field(0.6, ge=0.0)  # 1/s^2; removes the lag on an actor walking at constant speed
    kd: float = Field(0.05, ge=0.0)  # s
    derivative_tau_s: float = Field(0.15, gt=0.0)  # low-pass on the error derivative
    integral_limit_dps: float = Field(20.0, ge=0.0)  # most speed the integral term may contribute


class AxisLimits(_Frozen):
    """Speed, acceleration and joint range of one gimbal axis; a joint range of None means unlimited."""

    max_speed_dps: float = Field(gt=0.0)
    max_accel_dps2: float = Field(gt=0.0)
    joint_range_deg: tuple[float, float] | None = None
    soft_zone_deg: float = Field(10.0, gt=0.0)  # speed toward a joint limit falls to 0 across this zone

    @model_validator(mode="after")
    def _range_ordered(self) -> AxisLimits:
        if self.joint_range_deg is not None and self.joint_range_deg[0] >= self.joint_range_deg[1]:
            raise ValueError(f"joint_range_deg must be (low, high), low < high; got {self.joint_range_deg}")
        return self


class ControllerConfig(_Frozen):
    """Every tunable of the controller; defaults work with the controller called per frame at 10-30 Hz."""

    ablation: Ablation = "none"
    guide: CameraIntrinsics = CameraIntrinsics()
    star: CameraIntrinsics | None = None  # None: the star camera sees what the guide camera sees
    star_frame: tuple[int, int] | None = None  # the star camera's frame size (its aspect); None: the guide's
    zoom_levels: tuple[float, ...] = (1.0, 1.5, 2.0)
    scale_required_for_zoom: bool = True  # False: required points stay in guide space at any zoom

    # Leniency (paper): h = eta * clamp(0, 1, exp(q (d - a)) + v); Kalman R fixed.
    eta: tuple[float, float] = (0.05, 0.01)
    measurement_variance: float = Field(0.5, gt=0.0)  # Kalman R, screen fraction^2 (see leniency.py)
    leniency_reference_hz: float = Field(30.0, gt=0.0)
    # Turn the augmented points with the camera (IMU or dead-reckoned angles), so the leniency filter
    # smooths the actor's own motion and not the camera's; its lag then stays out of the control loop.
    compensate_camera_rotation: bool = True
    # Feed-forward of the augmented points' own angular velocity (needs the rotation compensation).
    feedforward: float = Field(0.0, ge=0.0)  # off: differentiating noisy tracks costs jerk (benchmarks.md)
    feedforward_tau_s: float = Field(1.0, gt=0.0)
    feedforward_max_dps: float = Field(1e9, gt=0.0)  # clip on each rate sample (an actor's own speed)

    # Weight ramps on visibility; a change of behavior membership ramps over the request's transition_s.
    appear_s: float = Field(1.0, gt=0.0)
    disappear_s: float = Field(1.0, gt=0.0)
    # An actor tracked again farther from its held augmented point than reacquire_jump (screen fraction)
    # plus reacquire_speed (screen fractions per second: a runner near the camera) times the time it was
    # unseen is taken for someone else the tracker re-identified: it appears anew, its weight from zero.
    reacquire_jump: float = Field(0.15, gt=0.0)
    reacquire_speed: float = Field(0.0, ge=0.0)  # 0: the distance alone (0.5 measured with "target")

    pid_yaw: PidGains = PidGains()
    pid_pitch: PidGains = PidGains()

    yaw: AxisLimits = AxisLimits(max_speed_dps=90.0, max_accel_dps2=60.0)
    pitch: AxisLimits = AxisLimits(max_speed_dps=60.0, max_accel_dps2=45.0, joint_range_deg=(-90.0, 45.0))
    roll: AxisLimits = AxisLimits(max_speed_dps=30.0, max_accel_dps2=60.0, joint_range_deg=(-30.0, 30.0))

    # Pan: trapezoidal speed profile toward the goal.
    pan_accel_dps2: float = Field(30.0, gt=0.0)
    pan_settle_gain: float = Field(2.0, gt=0.0)  # 1/s, speed per degree left near the goal

    # Bank: roll angle proportional to the smoothed lateral IMU acceleration, reached by a P loop.
    bank_deg_per_g: float = Field(40.0, ge=0.0)
    bank_smoothing_s: float = Field(0.5, gt=0.0)
    bank_max_deg: float = Field(20.0, ge=0.0)
    roll_gain: float = Field(1.5, ge=0.0)  # 1/s

    # Shake: seeded sum of sines, `shake` = 1.0 gives about this RMS speed per axis.
    shake_rms_dps: float = Field(4.0, ge=0.0)

    speed_smoothing_s: float = Field(0.1, gt=0.0)  # first-order low-pass on the commanded speed
    # Framing smoothing over framing_smoothing_s. "speed": a first-order low-pass on the framing speed,
    # inside the camera's loop (its lag makes the PID overshoot: damping about 0.45 at 0.5 s). "target":
    # the framing target (the world direction the tracked points ask for) through a critically damped
    # tracking filter outside the loop, with the camera's own turn passed at once and the target's own
    # speed fed forward (target_feedforward) while it is seen. Measured in docs/benchmarks.md (issue 14).
    framing_filter: Literal["speed", "target"] = "speed"
    framing_smoothing_s: float = Field(0.5, gt=0.0)
    target_feedforward: float = Field(1.0, ge=0.0)
    stop_below_dps: float = Field(0.01, ge=0.0)  # smaller speeds are sent as exactly zero
    max_dt_s: float = Field(0.5, gt=0.0)  # a longer gap between updates counts as this long

    @model_validator(mode="after")
    def _valid(self) -> ControllerConfig:
        if not self.zoom_levels or any(z <= 0.0 for z in self.zoom_levels):
            raise ValueError(f"zoom_levels must be positive, got {self.zoom_levels}")
        if any(e <= 0.0 for e in self.eta):
            raise ValueError(f"eta caps must be positive, got {self.eta}")
        return self

    @property
    def star_camera(self) -> CameraIntrinsics:
        """The star camera's intrinsics (the guide camera's when none are given)."""
        return self.star if self.star is not None else self.guide
