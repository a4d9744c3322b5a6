"""The small async interface every gimbal implementation (SimpleBGC, emulator, fake) provides."""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True, slots=True)
class Telemetry:
    """One gimbal state sample at host time `t` (s); angles in degrees, rates in deg/s, acc in g."""

    t: float
    imu_angles: tuple[float, float, float]  # roll, pitch, yaw of the camera (IMU)
    joint_angles: tuple[float, float, float]  # roll, pitch, yaw of the motors (encoders)
    gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)  # roll, pitch, yaw rates
    acc: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y, z of the camera IMU


@dataclass(frozen=True, slots=True)
class SpeedCommand:
    """Camera-frame angular speeds to hold until the next command, in deg/s."""

    yaw_dps: float = 0.0
    pitch_dps: float = 0.0
    roll_dps: float = 0.0


class Gimbal(Protocol):
    """A motorized gimbal driven by camera-frame speeds, streaming its telemetry."""

    async def open(self) -> None:
        """Connect, handshake, configure and start the control and telemetry tasks."""
        ...

    def set_speed(self, command: SpeedCommand) -> None:
        """Request these speeds; the control task sends the latest request at its own rate."""
        ...

    def latest(self) -> Telemetry | None:
        """The newest telemetry sample, or None before the first one."""
        ...

    def telemetry(self) -> AsyncIterator[Telemetry]:
        """Every telemetry sample from now on, as an async stream."""
        ...

    def events(self) -> AsyncIterator[GimbalEvent]:
        """Every operator-facing event (errors, reconnects, watchdog stops) from now on."""
        ...

    async def close(self) -> None:
        """Send zero speed, then release control, then disconnect."""
        ...


@dataclass(frozen=True, slots=True)
class GimbalEvent:
    """Something the operator should hear about: a reconnect, a watchdog stop, a board error.

    `kind` is one of: connected, disconnected, reconnected, watchdog, watchdog_recovered,
    telemetry_lost, telemetry_recovered, board_error, link_errors, fatal.
    """

    t: float
    kind: str
    message: str
    fatal: bool = False
