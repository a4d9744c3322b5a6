"""FakeGimbal: an in-process Gimbal for other units' tests; records every request, moves kinematically."""

from __future__ import annotations

from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.link import DriverStreams
from lookout.runtime.clock import Clock, FakeClock


class FakeGimbal(DriverStreams):
    """A Gimbal whose joints follow the last requested speed exactly when `advance(dt)` is called."""

    def __init__(self, clock: Clock | None = None, start: Telemetry | None = None) -> None:
        self.clock: Clock = clock or FakeClock()
        super().__init__(self.clock)
        self.commands: list[tuple[float, SpeedCommand]] = []
        self.opened = False
        self.closed = False
        self.released = False
        self._latest = start
        self._angles = list(start.joint_angles) if start else [0.0, 0.0, 0.0]

    async def open(self) -> None:
        """Mark the fake open and publish the starting sample."""
        self.opened = True
        self.push_telemetry(self._sample())

    def set_speed(self, command: SpeedCommand) -> None:
        """Record the request with the clock's time."""
        self.commands.append((self.clock.now(), command))

    def release(self, released: bool = True) -> None:
        """Record whether control is handed back to the board."""
        self.released = released

    async def close(self) -> None:
        """Record a final zero-speed request and end the streams."""
        self.set_speed(SpeedCommand())
        self.closed = True
        self._close_streams()

    @property
    def last_command(self) -> SpeedCommand:
        """The newest request (zero before any)."""
        return self.commands[-1][1] if self.commands else SpeedCommand()

    def advance(self, dt: float) -> Telemetry:
        """Integrate the last requested speed over `dt` and publish the resulting sample."""
        cmd = self.last_command
        for i, v in enumerate((cmd.roll_dps, cmd.pitch_dps, cmd.yaw_dps)):
            self._angles[i] += v * dt
        sample = self._sample(gyro=(cmd.roll_dps, cmd.pitch_dps, cmd.yaw_dps))
        self.push_telemetry(sample)
        return sample

    def push_telemetry(self, sample: Telemetry) -> None:
        """Publish `sample` as the newest telemetry."""
        self._angles = list(sample.joint_angles)
        self._publish(sample)

    def push_event(self, kind: str, message: str, fatal: bool = False) -> None:
        """Publish an operator-facing event."""
        self._emit(kind, message, fatal)

    def _sample(self, gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Telemetry:
        angles = (self._angles[0], self._angles[1], self._angles[2])
        return Telemetry(self.clock.now(), angles, angles, gyro, (0.0, 0.0, 1.0))
