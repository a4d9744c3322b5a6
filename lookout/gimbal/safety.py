"""Pure control-side safety: request watchdog, speed/acceleration clamping and soft joint limits."""

from __future__ import annotations

import math
from dataclasses import dataclass

from lookout.gimbal.commands import Control, Vec3, build_control
from lookout.gimbal.interface import SpeedCommand, Telemetry

Limits = tuple[float, float]


@dataclass(frozen=True, slots=True)
class MotionLimits:
    """What the control loop may ask of the gimbal; axes roll, pitch, yaw; None = no joint limit."""

    max_speed_dps: float = 180.0
    max_accel_dps2: float = 720.0
    joint_limits: tuple[Limits | None, Limits | None, Limits | None] = (
        (-40.0, 40.0),
        (-85.0, 55.0),
        (-160.0, 160.0),
    )
    soft_margin_deg: float = 2.0  # stop this far inside each joint limit
    lookahead_s: float = 0.03  # telemetry and command latency the braking allows for


class RequestWatchdog:
    """Tells whether the newest speed request is fresh; reports each stall and recovery once."""

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._last: float | None = None
        self._stalled = False
        self.trips = 0

    def post(self, t: float) -> None:
        """A request arrived at time `t`."""
        self._last = t

    def fresh(self, now: float) -> bool:
        """True while the last request is younger than the timeout."""
        return self._last is not None and now - self._last <= self.timeout_s

    def update(self, now: float) -> str | None:
        """'fired' when requests just went stale, 'recovered' when they just resumed, else None."""
        fresh = self.fresh(now)
        if not fresh and not self._stalled and self._last is not None:
            self._stalled = True
            self.trips += 1
            return "fired"
        if fresh and self._stalled:
            self._stalled = False
            return "recovered"
        return None


def braking_speed(distance_deg: float, accel_dps2: float, dt: float) -> float:
    """The largest speed that can still stop within `distance_deg` at `accel_dps2`, in steps of dt."""
    if distance_deg <= 0:
        return 0.0
    half = accel_dps2 * dt / 2.0
    return math.sqrt(2.0 * accel_dps2 * distance_deg + half * half) - half


class SpeedShaper:
    """Clamps requested speeds to max speed and acceleration and brakes before joint limits."""

    def __init__(self, limits: MotionLimits) -> None:
        self.limits = limits
        self._prev: list[float] = [0.0, 0.0, 0.0]

    @property
    def last(self) -> Vec3:
        """The last shaped speeds, roll, pitch, yaw."""
        return (self._prev[0], self._prev[1], self._prev[2])

    def reset(self, speeds: Vec3 = (0.0, 0.0, 0.0)) -> None:
        """Forget the history: the gimbal is known to move at `speeds` now."""
        self._prev = list(speeds)

    def shape(self, requested: Vec3, joints: Vec3 | None, dt: float) -> Vec3:
        """Speeds to send now for `requested` (roll, pitch, yaw), given joint angles if known."""
        lim = self.limits
        a = lim.max_accel_dps2
        out = []
        for i in range(3):
            v = max(-lim.max_speed_dps, min(lim.max_speed_dps, requested[i]))
            prev = self._prev[i]
            bounds = lim.joint_limits[i]
            if joints is not None and bounds is not None:
                at = joints[i] + prev * lim.lookahead_s
                v = min(v, braking_speed(bounds[1] - lim.soft_margin_deg - at, a, dt))
                v = max(v, -braking_speed(at - bounds[0] - lim.soft_margin_deg, a, dt))
            v = max(prev - a * dt, min(prev + a * dt, v))
            if joints is not None and bounds is not None:
                # The acceleration bound must never push further into a limit than braking allows.
                at = joints[i] + prev * lim.lookahead_s
                if at >= bounds[1] - lim.soft_margin_deg:
                    v = min(v, 0.0)
                if at <= bounds[0] + lim.soft_margin_deg:
                    v = max(v, 0.0)
            out.append(v)
        self._prev = out
        return (out[0], out[1], out[2])


@dataclass(frozen=True, slots=True)
class TickDecision:
    """What one control tick sends: speeds (roll, pitch, yaw) and events to report."""

    speeds: Vec3
    events: tuple[str, ...] = ()


class ControlCore:
    """The pure part of the control loop: latest request -> watchdog -> shaping -> speeds to send."""

    def __init__(
        self,
        limits: MotionLimits,
        watchdog_s: float = 0.1,
        telemetry_timeout_s: float = 0.5,
    ) -> None:
        self.shaper = SpeedShaper(limits)
        self.watchdog = RequestWatchdog(watchdog_s)
        self.telemetry_timeout_s = telemetry_timeout_s
        self._request: tuple[SpeedCommand, float] | None = None
        self._telemetry_ok = True
        self._last_tick: float | None = None

    def request(self, command: SpeedCommand, t: float) -> None:
        """Record the newest request (safe to call from another thread: one tuple assignment)."""
        self._request = (command, t)

    def reset(self) -> None:
        """After a reconnect: the gimbal is stopped and nothing is known."""
        self.shaper.reset()
        self._last_tick = None

    def tick(self, now: float, telemetry: Telemetry | None) -> TickDecision:
        """Speeds (roll, pitch, yaw) to send at `now` and the events this tick raised."""
        dt = 0.0125 if self._last_tick is None else max(1e-4, min(0.1, now - self._last_tick))
        self._last_tick = now
        events: list[str] = []
        req = self._request
        if req is not None:
            self.watchdog.post(req[1])
        state = self.watchdog.update(now)
        if state == "fired":
            events.append("watchdog")
        elif state == "recovered":
            events.append("watchdog_recovered")
        stale = telemetry is None or now - telemetry.t > self.telemetry_timeout_s
        if stale and self._telemetry_ok:
            events.append("telemetry_lost")
        elif not stale and not self._telemetry_ok:
            events.append("telemetry_recovered")
        self._telemetry_ok = not stale
        if req is None or stale or not self.watchdog.fresh(now):
            self.shaper.reset()
            return TickDecision((0.0, 0.0, 0.0), tuple(events))
        cmd = req[0]
        wanted = (cmd.roll_dps, cmd.pitch_dps, cmd.yaw_dps)
        joints = telemetry.joint_angles if telemetry is not None else None
        return TickDecision(self.shaper.shape(wanted, joints, dt), tuple(events))


class ControlStep:
    """One control tick without I/O: ControlCore's decision as a CONTROL payload in board signs."""

    def __init__(
        self,
        limits: MotionLimits,
        watchdog_s: float,
        telemetry_timeout_s: float,
        signs: Vec3 = (1.0, 1.0, 1.0),
        high_res_speed: bool = False,
    ) -> None:
        self.core = ControlCore(limits, watchdog_s, telemetry_timeout_s)
        self.signs = signs
        self.high_res_speed = high_res_speed

    def payload(
        self, now: float, telemetry: Telemetry | None, homing: Control | None
    ) -> tuple[bytes, tuple[str, ...]]:
        """The CONTROL payload to send at `now` (the homing move when one runs) and this tick's events."""
        decision = self.core.tick(now, telemetry)
        if homing is not None:
            return build_control(homing), decision.events
        s, v = self.signs, decision.speeds
        control = Control.speeds(v[0] * s[0], v[1] * s[1], v[2] * s[2], self.high_res_speed)
        return build_control(control), decision.events
