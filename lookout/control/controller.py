"""The controller: a behavior's request plus the tracker's observation in, camera-frame speeds out.

Per frame and actor: tracked point -> augmented point (leniency Kalman filter, turned with the camera) and
required point (S_z, then a critically damped glide) -> weighted Procrustes translation T^c -> angle error
through the guide camera's pinhole -> the target smoothed outside the camera's loop (a critically damped
tracking filter on the world direction T^c asks for; the camera's own turn passes at once) -> PID plus the
smoothed target's speed (and optional feed-forward of the augmented points' motion), scaled by
min(1, sum of weights). Pan, bank, shake and hold add or replace speeds; then velocity fading from the
previous behavior, a short speed low-pass, and the speed, acceleration and joint limits. The `standard`
ablation skips every filter, ramp, fade, low-pass and the acceleration limit.

`update` folds in a new frame; `tick` evaluates the same control law between frames, at the gimbal's
80 Hz: each augmented point is the leniency filter's state (a constant-position model, so its prediction
is the same world direction) turned by the gimbal's measured rotation since it was last seen, the required
points glide on, the weights ramp on, and the PID, fade, low-pass and limits run at the tick's dt. The
`standard` ablation has no prediction: its tick repeats the last frame's speeds.

Sign convention (as SimpleBGC and the simulator's virtual camera): positive yaw turns the view right (+x on
screen), positive pitch turns it down (+y), so a positive screen error gives a positive speed. Joint angles
are assumed to grow with the camera-frame speed of the same axis (small-angle approximation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from lookout.control.actors import ActorState, PointStep
from lookout.control.config import ControllerConfig
from lookout.control.geometry import angle_error
from lookout.control.limits import clamp_speed, joint_soft_stop, slew
from lookout.control.motions import BankDriver, PanDriver, Shake, lateral_acceleration, wrap_deg
from lookout.control.pid import Pid
from lookout.control.procrustes import weighted_mean, weighted_translation
from lookout.control.request import ControlRequest, RequestKind, is_new_behavior
from lookout.control.target import TargetFilter
from lookout.control.weights import WeightRamp, smoothstep
from lookout.control.zoom import AutoZoom, nearest_level, zoom_scale
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.observations import FrameObservation, tracked_point

Point = tuple[float, float]
Speeds = tuple[float, float, float]  # yaw, pitch, roll in deg/s


@dataclass(frozen=True, slots=True)
class ControllerDebug:
    """The controller's inner state at one update, for overlays, logs and tests (screen fractions)."""

    kind: RequestKind | None = None
    tracked: Mapping[str, Point] = field(default_factory=dict)
    augmented: Mapping[str, Point] = field(default_factory=dict)
    required: Mapping[str, Point] = field(default_factory=dict)
    weights: Mapping[str, float] = field(default_factory=dict)
    h: Mapping[str, Point] = field(default_factory=dict)
    error: Point | None = None  # T^c, or None when no actor has weight
    error_deg: Point = (0.0, 0.0)  # (yaw, pitch) turn that T^c asks for
    confidence: float = 0.0  # min(1, sum of weights): scales the framing speed
    fade: float = 1.0  # 0 at a behavior change, 1 once the new behavior's speed is fully in
    scale: Point = (1.0, 1.0)  # S_z: the star camera's frame as a centred fraction of the guide frame
    zoom: float = 1.0  # the star camera's zoom level now (automatic zoom's choice, or the request's)


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """The speed to send; `release` asks the caller to give the gimbal back (manual mode)."""

    speed: SpeedCommand
    release: bool
    debug: ControllerDebug


class Controller:
    """Pure synchronous controller: `update` once per guide-camera frame, `tick` at the gimbal rate."""

    def __init__(self, config: ControllerConfig | None = None, seed: int = 0) -> None:
        self.config = config if config is not None else ControllerConfig()
        self._shake = Shake(seed)
        self._pid = (Pid(self.config.pid_yaw), Pid(self.config.pid_pitch))
        self._bank = BankDriver(self.config.bank_smoothing_s)
        self._auto_zoom = AutoZoom(self.config.zoom_levels)
        self._target = TargetFilter(self.config.framing_smoothing_s)
        self.reset()

    @property
    def full(self) -> bool:
        """False for the `standard` ablation (raw points, no filters, no fading, no acceleration limit)."""
        return self.config.ablation != "standard"

    def reset(self) -> None:
        """Forget everything: the next update starts from rest, as after manual mode."""
        self._actors: dict[str, ActorState] = {}
        self._last_t: float | None = None  # time of the previous evaluation (frame or tick)
        self._frame_t: float | None = None  # time of the previous frame
        self._request: ControlRequest | None = None
        self._observation: FrameObservation | None = None
        self._last: ControlOutput | None = None
        self._output: Speeds = (0.0, 0.0, 0.0)
        self._angles: Speeds = (0.0, 0.0, 0.0)  # dead-reckoned (yaw, pitch, roll) without telemetry
        self._seen_angles: Speeds | None = None  # camera angles at the previous evaluation
        self._fade_from: Speeds = (0.0, 0.0, 0.0)
        self._fade_start = 0.0
        self._pan: PanDriver | None = None
        self._target.reset()
        self._framing_speed: Point = (0.0, 0.0)  # (yaw, pitch) deg/s, low-passed
        self._level = 1.0  # zoom level of the previous update
        self._frame_size: tuple[int, int] | None = None  # the guide camera's, from its frames
        self.scale: Point = (1.0, 1.0)  # S_z in use: cues judge the star frame with it
        for pid in self._pid:
            pid.reset()

    def update(
        self,
        t: float,
        request: ControlRequest | None,
        observation: FrameObservation,
        telemetry: Telemetry | None = None,
        behavior_changed: bool = False,
        now: float | None = None,
    ) -> ControlOutput:
        """Speeds after the frame observed at time `t` (s); `behavior_changed` marks a new behavior's start.

        `now` is when the law is evaluated (default `t`): the clock `tick` runs on, later than the
        frame's own time by the tracker's latency. Without the flag a change is still seen when the kind,
        the framed actors or a per-behavior setting (zoom, shake, bank gain, transition) differ from the
        previous request. A None request (manual mode) gives zero speed with `release` set and resets.
        """
        if request is None:
            self.reset()
            return ControlOutput(SpeedCommand(), release=True, debug=ControllerDebug())
        frame_dt = 0.0 if self._frame_t is None else _clamped(t - self._frame_t, self.config.max_dt_s)
        if self._frame_t is None or t > self._frame_t:
            self._frame_t = t
        self._observation = observation
        return self._evaluate(t if now is None else now, request, telemetry, behavior_changed, frame_dt)

    def tick(self, t: float, telemetry: Telemetry | None = None) -> ControlOutput | None:
        """Speeds at time `t` between frames, from the last frame's request and observation and the
        gimbal's rotation since; None before the first frame (or after manual mode)."""
        if self._request is None or self._last is None:
            return None
        if not self.full:
            return self._last
        return self._evaluate(t, self._request, telemetry, False, None)

    def _evaluate(
        self,
        t: float,
        request: ControlRequest,
        telemetry: Telemetry | None,
        behavior_changed: bool,
        frame_dt: float | None,
    ) -> ControlOutput:
        if telemetry is not None and not all(
            math.isfinite(v) for v in (*telemetry.imu_angles, *telemetry.joint_angles, *telemetry.acc)
        ):
            telemetry = None  # a corrupt sample: dead-reckon this once rather than steer by NaN
        first = self._last_t is None
        dt = 0.0 if self._last_t is None else _clamped(t - self._last_t, self.config.max_dt_s)
        if self._last_t is None or t > self._last_t:
            self._last_t = t
        angles = self._camera_angles(telemetry, dt)
        changed = behavior_changed or is_new_behavior(self._request, request)
        if changed:
            self._begin_behavior(t, request, angles)
        self._request = request
        if telemetry is not None:
            roll, pitch, _ = telemetry.imu_angles
            self._bank.observe(lateral_acceleration(telemetry.acc, roll, pitch), dt)

        turn = (0.0, 0.0)
        if self._seen_angles is not None:
            turn = (wrap_deg(angles[0] - self._seen_angles[0]), angles[1] - self._seen_angles[1])
        self._seen_angles = angles
        assert self._observation is not None
        yaw, pitch, debug = self._framing(t, request, self._observation, dt, frame_dt, changed, turn, first)
        if self.full and request.kind in ("frame", "bank") and self.config.framing_filter == "speed":
            # A low-pass over a few frames on the framing speed keeps the 10-30 Hz tracks' steps out of the
            # motion (planned motions, pan and bank, need none); inside the loop it lags (framing_filter).
            a = dt / (self.config.framing_smoothing_s + dt) if dt > 0.0 else 0.0
            old = self._framing_speed
            self._framing_speed = (old[0] + a * (yaw - old[0]), old[1] + a * (pitch - old[1]))
            yaw, pitch = self._framing_speed
        if request.kind == "pan" and self._pan is not None:
            yaw, pitch = self._pan.speeds((angles[0], angles[1]))
        elif request.kind == "hold":
            yaw, pitch = 0.0, 0.0
        roll = self._roll_speed(request, telemetry, angles)
        if request.shake > 0.0:
            sy, sp, sr = self._shake.sample(t)
            amp = request.shake * self.config.shake_rms_dps
            yaw, pitch, roll = yaw + amp * sy, pitch + amp * sp, roll + 0.5 * amp * sr

        fade = 1.0
        if self.full:
            fade = smoothstep((t - self._fade_start) / max(request.transition_s, 1e-3))
            yaw, pitch, roll = (
                fade * new + (1.0 - fade) * old
                for new, old in zip((yaw, pitch, roll), self._fade_from, strict=True)
            )
            alpha = dt / (self.config.speed_smoothing_s + dt) if dt > 0.0 else 0.0
            yaw, pitch, roll = (
                old + alpha * (new - old) for new, old in zip((yaw, pitch, roll), self._output, strict=True)
            )
        if not all(math.isfinite(v) for v in (yaw, pitch, roll)):
            # A non-finite request value got through: forget the framing state and slow down to a stop.
            self._actors.clear()
            for pid in self._pid:
                pid.reset()
            yaw, pitch, roll = (v if math.isfinite(v) else 0.0 for v in (yaw, pitch, roll))
        out = self._limit((yaw, pitch, roll), telemetry, dt)
        self._output = out
        self._angles = angles
        debug = replace(debug, kind=request.kind, fade=fade)
        self._last = ControlOutput(SpeedCommand(out[0], out[1], out[2]), release=False, debug=debug)
        return self._last

    def _camera_angles(self, telemetry: Telemetry | None, dt: float) -> Speeds:
        if telemetry is None:  # dead-reckon from the speeds sent since the previous evaluation
            return tuple(a + s * dt for a, s in zip(self._angles, self._output, strict=True))  # type: ignore[return-value]
        roll, pitch, yaw = telemetry.imu_angles
        return (yaw, pitch, roll)

    def _begin_behavior(self, t: float, request: ControlRequest, angles: Speeds) -> None:
        self._fade_start = t
        self._fade_from = self._output
        previous = self._request
        if previous is None or previous.kind not in ("frame", "bank"):
            for pid in self._pid:
                pid.reset()
            self._target.reset()
            self._framing_speed = (self._output[0], self._output[1])
        self._pan = None
        self._auto_zoom.reset(nearest_level(request.zoom, self.config.zoom_levels))
        if request.kind == "pan" and request.pan is not None:
            self._pan = PanDriver(
                request.pan, (angles[0], angles[1]), self.config.pan_accel_dps2, self.config.pan_settle_gain
            )
        for actor in self._actors.values():
            actor.ramp_s = request.transition_s

    def _framing(
        self,
        t: float,
        request: ControlRequest,
        observation: FrameObservation,
        dt: float,
        frame_dt: float | None,
        changed: bool,
        turn: Point,
        first: bool,
    ) -> tuple[float, float, ControllerDebug]:
        cfg = self.config
        self._frame_size = observation.frame_size
        members = (
            {target.actor: target for target in request.targets} if request.kind in ("frame", "bank") else {}
        )
        level = nearest_level(request.zoom, cfg.zoom_levels)
        if request.zoom_height is not None:
            heights = [
                box[3] / observation.frame_size[1]
                for a in members
                if (box := observation.actor(a).visible_box) is not None
            ]
            level = self._auto_zoom.update(t, heights, request.zoom_height, lambda z: self._scale(z)[1])
        scale = self.scale = self._scale(level)
        jump = changed or level != self._level
        step = PointStep(scale, request.transition_s, dt, turn, jump, frame_dt, self._half())
        self._level = level
        for actor_id in members:
            if actor_id not in self._actors:
                seen = observation.actor(actor_id).visible
                # Only the very first evaluation may start at full weight (the speed fade alone keeps
                # that start smooth); a repeated or backward timestamp later must not skip the ramp.
                ramp = WeightRamp(binary=cfg.ablation != "none", weight=1.0 if first and seen else 0.0)
                ramp_s = request.transition_s if changed else cfg.appear_s
                self._actors[actor_id] = ActorState(ramp, ramp_s=ramp_s, visible=seen)
        tracked: dict[str, Point] = {}
        augmented: dict[str, Point] = {}
        required: dict[str, Point] = {}
        weights: dict[str, float] = {}
        hs: dict[str, Point] = {}
        for actor_id, actor in list(self._actors.items()):
            target = members.get(actor_id)
            obs = observation.actor(actor_id)
            visible = obs.box is not None and obs.visible and all(math.isfinite(v) for v in obs.box)
            if visible and obs.box is not None:
                now_at = tracked_point(obs.box, observation.frame_size)
                if not actor.visible and actor.jumped(now_at, cfg, self.full):
                    # Back far from where it was held: a re-identification, not motion. It appears anew,
                    # its weight ramping in from zero (a new augmented point at the new place).
                    actor.weight = WeightRamp(binary=cfg.ablation != "none")
                actor.tracked = tracked[actor_id] = now_at
            if visible != actor.visible:
                actor.ramp_s = cfg.appear_s if visible else cfg.disappear_s
                actor.visible = visible
            actor.unseen_s = 0.0 if visible else actor.unseen_s + dt
            actor.advance(target, step, cfg, self.full)
            weight = actor.weight.step(
                visible and target is not None and actor.tracked is not None, actor.ramp_s, dt
            )
            if target is None and weight <= 0.0:
                del self._actors[actor_id]
                continue
            point = actor.augmented_point(self.full)
            if point is None or actor.required is None:
                continue
            augmented[actor_id], required[actor_id], weights[actor_id] = point, actor.required.point, weight
            if actor.leniency is not None:
                hs[actor_id] = actor.leniency.h
        ids = list(weights)
        error = weighted_translation(
            [augmented[i] for i in ids], [required[i] for i in ids], [weights[i] for i in ids]
        )
        confidence = min(1.0, sum(weights.values()))
        yaw = pitch = 0.0
        error_deg = (0.0, 0.0)
        if error is None:
            for pid in self._pid:
                pid.reset()
            self._target.reset()
        else:
            centre = weighted_mean([required[i] for i in ids], [weights[i] for i in ids])
            tx, ty = self._half()
            error_deg = (
                angle_error(centre[0] + error[0], centre[0], tx),
                angle_error(centre[1] + error[1], centre[1], ty),
            )
            smooth_target = self.full and cfg.framing_filter == "target"
            if smooth_target:
                error_deg = self._target.update(error_deg, turn, dt, confidence)
            total = sum(weights[i] for i in ids)
            ff = [
                cfg.feedforward * sum(weights[i] * self._actors[i].rate[axis] for i in ids) / total
                for axis in (0, 1)
            ]
            if smooth_target and any(self._actors[i].visible for i in ids):
                # The smoothed target's own speed keeps the camera at pace without the I term, but only
                # while the motion is seen: an unseen actor's last speed is no measurement of where it goes.
                ff = [f + cfg.target_feedforward * r for f, r in zip(ff, self._target.rate, strict=True)]
            yaw = confidence * (self._pid[0].update(error_deg[0], dt, cfg.yaw.max_speed_dps) + ff[0])
            pitch = confidence * (self._pid[1].update(error_deg[1], dt, cfg.pitch.max_speed_dps) + ff[1])
        debug = ControllerDebug(
            tracked=tracked,
            augmented=augmented,
            required=required,
            weights=weights,
            h=hs,
            error=error,
            error_deg=error_deg,
            confidence=confidence,
            scale=scale,
            zoom=level,
        )
        return yaw, pitch, debug

    def _scale(self, level: float) -> Point:
        """S_z at zoom `level` for the guide camera's frames (1 when points stay in guide space)."""
        cfg = self.config
        if not cfg.scale_required_for_zoom:
            return (1.0, 1.0)
        return zoom_scale(cfg.guide, cfg.star_camera, level, self._frame_size, cfg.star_frame)

    def _half(self) -> Point:
        """The guide camera's half tangents for the frames it delivers."""
        return self.config.guide.half_tangents(1.0, self._frame_size)

    def _roll_speed(self, request: ControlRequest, telemetry: Telemetry | None, angles: Speeds) -> float:
        if telemetry is None:
            return 0.0
        cfg = self.config
        goal = self._bank.target_roll(request.bank_gain, cfg.bank_deg_per_g, cfg.bank_max_deg)
        return cfg.roll_gain * (goal - angles[2])

    def _limit(self, wanted: Speeds, telemetry: Telemetry | None, dt: float) -> Speeds:
        cfg = self.config
        joints = (
            (None, None, None)
            if telemetry is None
            else (telemetry.joint_angles[2], telemetry.joint_angles[1], telemetry.joint_angles[0])
        )
        out = []
        for speed, previous, limits, joint in zip(
            wanted, self._output, (cfg.yaw, cfg.pitch, cfg.roll), joints, strict=True
        ):
            value = clamp_speed(speed, limits)
            if self.full:
                value = slew(value, previous, limits, dt)
            value = joint_soft_stop(value, joint, limits)
            out.append(0.0 if abs(value) < cfg.stop_below_dps else value)
        return (out[0], out[1], out[2])


def _clamped(dt: float, most: float) -> float:
    """A time step in [0, most]: a repeated or backward timestamp counts as no time."""
    return min(max(dt, 0.0), most)
