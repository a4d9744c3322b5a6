"""SimulatedGimbal: the driver's control step and wire format against an in-process Emulator, in sim time."""

from __future__ import annotations

from lookout.errors import GimbalProtocolError
from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import FrameParser, encode_v2
from lookout.gimbal.commands import Cmd
from lookout.gimbal.driver_config import DriverConfig, event_text
from lookout.gimbal.emulator import Emulator
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.link import DriverStreams
from lookout.gimbal.safety import ControlStep


class SimulatedGimbal(DriverStreams):
    """A Gimbal for closed-loop simulation: `advance(dt)` runs 80 Hz control ticks and the board model.

    Every CONTROL is encoded and parsed by the emulated board exactly as on a serial line, and
    telemetry comes back through the frame parser, so the simulator exercises the real codec,
    watchdog, clamping and soft limits deterministically (no threads, no real time).
    """

    def __init__(self, emulator: Emulator | None = None, config: DriverConfig | None = None) -> None:
        self.emulator = emulator or Emulator()
        self.config = config or DriverConfig()
        super().__init__(_BoardClock(self.emulator), telemetry_backlog=4096)
        cfg = self.config
        self.step = ControlStep(
            cfg.limits, cfg.watchdog_s, cfg.telemetry_timeout_s, cfg.signs, cfg.high_res_speed
        )
        self.parser = FrameParser(accept_v1=cfg.accept_v1)
        self._period = 1.0 / cfg.control_hz
        self._next_tick = self.emulator.t

    @property
    def now(self) -> float:
        """Sim time in seconds (the emulator's clock)."""
        return self.emulator.t

    async def open(self) -> None:
        """Configure the board (watchdog, acceleration, NO_CONFIRM) and start its telemetry stream."""
        accel = min(65535, round(self.config.limits.max_accel_dps2))
        config = c.ControlConfig(self.config.board_timeout_ms, acc_limit_dps2=(accel,) * 3, no_confirm=True)
        self.emulator.feed(encode_v2(Cmd.CONTROL_CONFIG, c.build_control_config(config)))
        interval = max(1, round(1000.0 / self.config.telemetry_hz))
        stream = rt.StreamInterval(Cmd.REALTIME_DATA_CUSTOM, interval, rt.STREAM_FLAGS)
        self.emulator.feed(encode_v2(Cmd.DATA_STREAM_INTERVAL, rt.build_stream_interval(stream)))
        self._advance_board(2.0 * self.emulator.config.latency_s + interval / 1000.0)

    def set_speed(self, command: SpeedCommand) -> None:
        """Request speeds at the current sim time."""
        self.step.core.request(command, self.now)

    async def close(self) -> None:
        """Zero speed, then NO_CONTROL, as the real driver does."""
        self.emulator.feed(encode_v2(Cmd.CONTROL, c.build_control(c.Control.speeds(0.0, 0.0, 0.0))))
        self.emulator.feed(encode_v2(Cmd.CONTROL, c.build_control(c.Control.release())))
        self._advance_board(2.0 * self.emulator.config.latency_s + 0.001)
        self._close_streams()

    def advance(self, dt: float) -> Telemetry | None:
        """Run the control loop and the board for `dt` seconds of sim time; returns the newest sample."""
        end = self.now + dt
        while self._next_tick <= end + 1e-12:
            self._advance_board(self._next_tick - self.now)
            payload, events = self.step.payload(self.now, self._latest, None)
            for kind in events:
                self._emit(kind, event_text(kind, self.config))
            self.emulator.feed(encode_v2(Cmd.CONTROL, payload))
            self._next_tick += self._period
        self._advance_board(end - self.now)
        return self._latest

    def _advance_board(self, dt: float) -> None:
        if dt > 0:
            self.emulator.step(dt)
        for frame in self.parser.feed(self.emulator.read()):
            if frame.cmd == Cmd.REALTIME_DATA_CUSTOM:
                try:
                    data = rt.parse_realtime_custom(frame.payload, rt.STREAM_FLAGS)
                except GimbalProtocolError:
                    continue
                self._publish(rt.to_telemetry(data, self.now, self.config.signs))


class _BoardClock:
    """The emulated board's clock as a Clock; sim time moves only with the emulator, so nothing sleeps."""

    def __init__(self, emulator: Emulator) -> None:
        self.emulator = emulator

    def now(self) -> float:
        """Sim time in seconds."""
        return self.emulator.t

    async def sleep(self, seconds: float) -> None:
        """Refused: sim time advances only through SimulatedGimbal.advance."""
        raise RuntimeError("sim time advances only through SimulatedGimbal.advance")
