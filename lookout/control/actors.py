"""One framed actor's control state: its weight, its augmented point (the leniency filter, turned with the
camera) and its required point's glide, advanced at each frame and each gimbal tick between frames."""

from __future__ import annotations

import math
from dataclasses import dataclass

from lookout.control.config import ControllerConfig
from lookout.control.geometry import rotate_point, screen_angle
from lookout.control.leniency import LeniencyFilter
from lookout.control.request import FramingTarget
from lookout.control.required import RequiredPointFilter
from lookout.control.weights import WeightRamp
from lookout.control.zoom import scale_point, scale_radii

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PointStep:
    """What one evaluation knows for every actor's points."""

    scale: Point  # S_z
    transition_s: float
    dt: float
    turn: Point  # camera (yaw, pitch) turn since the previous update, deg
    jump: bool  # required points may jump now (behavior or zoom change): no target velocity
    frame_dt: float | None  # time since the previous frame for a new frame, None between frames
    half: Point  # the guide camera's half tangents for its frames


@dataclass(slots=True)
class ActorState:
    """An actor the controller frames or is fading out."""

    weight: WeightRamp
    leniency: LeniencyFilter | None = None
    required: RequiredPointFilter | None = None
    target: Point = (0.5, 0.5)
    member: bool = False
    ramp_s: float = 1.0
    visible: bool = False
    tracked: Point | None = None
    unseen_s: float = 0.0  # how long the actor has not been visible
    rate: Point = (0.0, 0.0)  # smoothed world angular velocity of the augmented point (deg/s)
    frame_target: Point = (0.5, 0.5)  # the target as the last frame's request gave it
    target_velocity: Point = (0.0, 0.0)  # of the required point (a path), screen fractions per second

    def augmented_point(self, full: bool) -> Point | None:
        """p^A: the leniency filter's point (the standard ablation: the tracked point while visible)."""
        if not full:
            return self.tracked if self.visible else None
        return self.leniency.point if self.leniency is not None else None

    def jumped(self, point: Point, config: ControllerConfig, full: bool) -> bool:
        """True when a reappearing actor's tracked point is farther from its held augmented point than it
        could have gone while unseen: reacquire_jump plus reacquire_speed times the time unseen (screen
        fractions; the standard ablation has no augmented point)."""
        if not full or self.leniency is None or self.weight.weight <= 0.0:
            return False
        held = self.leniency.point
        reach = config.reacquire_jump + config.reacquire_speed * self.unseen_s
        return math.hypot(point[0] - held[0], point[1] - held[1]) > reach

    def advance(
        self, target: FramingTarget | None, step: PointStep, config: ControllerConfig, full: bool
    ) -> None:
        """Move the required point on toward `target` and fold the tracked point (on a frame) into the
        augmented point, after turning it with the camera."""
        if target is not None and step.frame_dt is not None:
            new = scale_point(target.at, step.scale)
            velocity = (0.0, 0.0)
            if self.member and not step.jump and step.frame_dt > 0.0:
                old = self.frame_target
                velocity = ((new[0] - old[0]) / step.frame_dt, (new[1] - old[1]) / step.frame_dt)
            self.target = self.frame_target = new
            self.target_velocity = velocity
        if step.frame_dt is not None:
            self.member = target is not None
        if not full:
            self.required = RequiredPointFilter(self.target)  # raw: no glide
            return
        if self.required is None:
            self.required = RequiredPointFilter(self.target)
        else:
            # Between frames a path's target moves on at its last velocity.
            since = 0.0 if step.frame_dt is not None else step.dt
            v = self.target_velocity if self.member else (0.0, 0.0)
            self.target = (self.target[0] + v[0] * since, self.target[1] + v[1] * since)
            self.required.update(self.target, step.transition_s, step.dt, v)
        if self.leniency is not None and config.compensate_camera_rotation and step.turn != (0.0, 0.0):
            self.leniency.move_to(rotate_point(self.leniency.point, step.turn, step.half))
        if step.frame_dt is None or not self.visible or self.tracked is None:
            return  # between frames, and while the actor is not seen, the augmented point holds
        if self.leniency is None or self.weight.weight <= 0.0:
            radii = scale_radii(target.leniency if target is not None else (0.05, 0.05), step.scale)
            self.leniency = LeniencyFilter(
                self.tracked, radii, config.eta, config.measurement_variance, config.leniency_reference_hz
            )
            self.rate = (0.0, 0.0)
            return
        if target is not None:
            self.leniency.set_radii(scale_radii(target.leniency, step.scale))
        before = self.leniency.point
        after = self.leniency.update(self.tracked, step.frame_dt)
        if step.frame_dt > 0.0:
            # The augmented point's own angular velocity (camera turn removed above), low-passed.
            alpha = step.frame_dt / (config.feedforward_tau_s + step.frame_dt)
            most = config.feedforward_max_dps  # a faster apparent move is a tracker jump
            rate = [
                r + alpha * (_clip((screen_angle(a, k) - screen_angle(b, k)) / step.frame_dt, most) - r)
                for r, a, b, k in zip(self.rate, after, before, step.half, strict=True)
            ]
            self.rate = (rate[0], rate[1])


def _clip(value: float, most: float) -> float:
    return max(-most, min(most, value))
