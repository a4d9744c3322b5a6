"""Driver settings: DriverConfig, built from the gimbal settings section, and event wording."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from lookout.errors import ConfigError
from lookout.gimbal.commands import Vec3
from lookout.gimbal.failsafe import board_timeout_problem, heartbeat_problem
from lookout.gimbal.safety import MotionLimits
from lookout.settings import GimbalSettings


@dataclass(frozen=True, slots=True)
class DriverConfig:
    """How the driver talks to the board and how fast it may move it."""

    baud: int = 115200
    control_hz: float = 80.0
    limits: MotionLimits = field(default_factory=MotionLimits)
    watchdog_s: float = 0.1  # host-side: zero speed when no fresh request for this long
    board_timeout_ms: int = 250  # board-side CONTROL_CONFIG TIMEOUT_MS: the last fail-safe, never off
    host_timeout_s: float = 0.25  # control process: no host heartbeat for this long -> zero, release
    control_timeout_s: float = 0.2  # host: no control-loop heartbeat for this long -> zero, release, fatal
    heartbeat_period_s: float = 0.02  # how often the host beats and checks the control loop's beat
    telemetry_hz: float = 50.0
    telemetry_timeout_s: float = 0.5  # no telemetry for this long: stop, soft limits are blind
    signs: Vec3 = (1.0, 1.0, 1.0)  # roll, pitch, yaw: LookOut convention -> board convention
    loop: Literal["process", "thread", "asyncio"] = "process"  # where the control loop runs
    spin_s: float = 0.001  # thread loop: wake this early, then spin to the deadline holding the GIL
    rt_priority: int | None = 10  # thread loop: SCHED_FIFO priority when allowed; None = never ask
    switch_interval_s: float | None = 0.0005  # thread loop: lower sys.setswitchinterval to this
    high_res_speed: bool = False  # 0.001 deg/s units for slow axes; needs firmware support (unverified)
    accept_v1: bool = False  # v1 frames from the board (old firmware); off: noise can fake their checksum
    reply_timeout_s: float = 0.5
    retries: int = 3
    reconnect_initial_s: float = 0.1
    reconnect_max_s: float = 2.0

    def __post_init__(self) -> None:
        problems = [
            board_timeout_problem(self.board_timeout_ms, self.control_hz),
            heartbeat_problem("host_timeout_s", self.host_timeout_s),
            heartbeat_problem("control_timeout_s", self.control_timeout_s),
        ]
        if not 0.0 < self.heartbeat_period_s < min(self.host_timeout_s, self.control_timeout_s) / 2:
            problems.append("heartbeat_period_s must be positive and under half of each heartbeat timeout")
        found = [p for p in problems if p is not None]
        if found:
            raise ConfigError("gimbal driver: " + "; ".join(found))


def driver_config(settings: GimbalSettings | None = None, **overrides: Any) -> DriverConfig:
    """A DriverConfig from the gimbal settings section, with keyword overrides."""
    g = settings or GimbalSettings()
    limits = MotionLimits(
        max_speed_dps=g.max_speed_dps,
        max_accel_dps2=g.max_accel_dps2,
        joint_limits=(g.roll_limits_deg, g.pitch_limits_deg, g.yaw_limits_deg),
    )
    values: dict[str, Any] = {
        "baud": g.baud,
        "control_hz": g.control_hz,
        "limits": limits,
        "watchdog_s": g.watchdog_ms / 1000.0,
        "board_timeout_ms": g.board_timeout_ms,
        "telemetry_hz": g.telemetry_hz,
        "signs": g.axis_signs,
        "loop": g.control_loop,
        "accept_v1": g.accept_v1,
    }
    values.update(overrides)
    return DriverConfig(**values)


def event_text(kind: str, config: DriverConfig) -> str:
    """Operator-facing wording of a control-loop event."""
    return _EVENT_TEXT.get(kind, kind).format(
        ms=round(config.watchdog_s * 1000), host_ms=round(config.host_timeout_s * 1000)
    )


_EVENT_TEXT: dict[str, str] = {
    "watchdog": "gimbal stopped: no fresh speed request for {ms} ms",
    "watchdog_recovered": "gimbal control resumed",
    "telemetry_lost": "gimbal stopped: no telemetry",
    "telemetry_recovered": "gimbal telemetry back",
    "host_stalled": "gimbal stopped and released: LookOut itself stalled (no heartbeat from it for"
    " {host_ms} ms)",
    "host_recovered": "LookOut's heartbeat is back; gimbal control resumed",
    "link_write_failed": "gimbal link: a CONTROL frame was cut short (the line would not take it)",
}
