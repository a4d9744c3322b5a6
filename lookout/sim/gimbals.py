"""The simulator's gimbals: the SimpleBGC emulator stepped in sim time, or any protocol's in real time."""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
from collections.abc import Callable

from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import Frame, FrameParser, encode
from lookout.gimbal.commands import Cmd
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.protocols import AnyGimbal, EmulatorService, make_gimbal
from lookout.gimbal.safety import ControlCore, MotionLimits
from lookout.runtime.clock import MonotonicClock

TICK_HZ = 80.0
MAX_COMMAND_AGE_S = 0.5
"""The real-time gimbal repeats a frame's speeds for at most this long, as the daemon's control task does."""
Limits = tuple[float, float]
TickHook = Callable[[float, Telemetry], SpeedCommand | None]
"""Called before each control tick after the first of an advance with (seconds since the advance began,
the newest telemetry); a command it returns is held from that tick on (the 80 Hz control law)."""


def emulator_config(start: tuple[float, float], yaw_limits: Limits, pitch_limits: Limits) -> EmulatorConfig:
    """An emulated board starting at (yaw, pitch) deg whose yaw/pitch joints stop at the world edge."""
    yaw, pitch = start
    return EmulatorConfig(
        start_joint_angles=(0.0, pitch, yaw),
        joint_limits=((-45.0, 45.0), pitch_limits, yaw_limits),
    )


def motion_limits(yaw_limits: Limits, pitch_limits: Limits) -> MotionLimits:
    """The driver's soft joint limits for the same world edge."""
    return MotionLimits(joint_limits=((-40.0, 40.0), pitch_limits, yaw_limits), soft_margin_deg=0.5)


class SteppedGimbal:
    """The emulator in process, advanced deterministically in sim time at 80 Hz.

    Each tick does what the SimpleBGC driver's control loop does: the same ControlCore (watchdog, speed and
    acceleration clamps, soft joint limits) decides the speeds, a CMD_CONTROL frame and a REALTIME_DATA_CUSTOM
    request go to the board as bytes, and the reply bytes are parsed back into telemetry.
    """

    def __init__(
        self, config: EmulatorConfig, limits: MotionLimits, hz: float = TICK_HZ, watchdog_s: float = 0.25
    ) -> None:
        self.emulator = Emulator(config)
        self.core = ControlCore(limits, watchdog_s=watchdog_s, telemetry_timeout_s=max(0.5, watchdog_s))
        self.period = 1.0 / hz
        self._parser = FrameParser()
        self.emulator.feed(_TELEMETRY_REQUEST)
        self.emulator.step(2.0 * config.latency_s)
        self._latest = self._read_telemetry(Telemetry(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        self._exact: list[tuple[float, float, float]] = []

    @property
    def t(self) -> float:
        """Sim time: the emulated board's clock."""
        return self.emulator.t

    def set_speed(self, command: SpeedCommand) -> None:
        """Hold these speeds from now on."""
        self.core.request(command, self.t)

    def latest(self) -> Telemetry:
        """The newest telemetry sample."""
        return self._latest

    async def advance(self, seconds: float, on_tick: TickHook | None = None) -> list[Telemetry]:
        """Run round(seconds * hz) control ticks; one telemetry sample per tick."""
        await asyncio.sleep(0)  # yield once a frame: Ctrl-C (the task's cancellation) lands here
        samples: list[Telemetry] = []
        for k in range(max(1, round(seconds / self.period))):
            if on_tick is not None and k > 0:
                command = on_tick(k * self.period, self._latest)
                if command is not None:
                    self.set_speed(command)
            decision = self.core.tick(self.t, self._latest)
            control = c.build_control(c.Control.speeds(*decision.speeds))
            self.emulator.feed(encode(Frame(Cmd.CONTROL, control)) + _TELEMETRY_REQUEST)
            self.emulator.step(self.period)
            self._latest = self._read_telemetry(self._latest)
            samples.append(self._latest)
            frame, joints = self.emulator.config.frame_angles, self.emulator.joint_angles
            self._exact.append((self.t, frame[2] + joints[2], frame[1] + joints[1]))
        return samples

    def exact_angles(self) -> list[tuple[float, float, float]]:
        """(t, yaw, pitch) of the emulated camera at each tick since the last call, unquantized (the
        telemetry's 20-bit angles step by 0.00034 deg, which alone reads as ~250 deg/s^3 jerk at 80 Hz)."""
        out, self._exact = self._exact, []
        return out

    async def close(self) -> None:
        """Nothing to release in process."""

    def _read_telemetry(self, previous: Telemetry) -> Telemetry:
        data = None
        for frame in self._parser.feed(self.emulator.read()):
            if frame.cmd == Cmd.REALTIME_DATA_CUSTOM:
                data = rt.parse_realtime_custom(frame.payload, SIM_FLAGS)
        if data is None:
            return previous
        return Telemetry(self.t, data.imu_angles, data.frame_cam_angles, data.gyro, data.acc)


SIM_FLAGS = c.CustomFlag.IMU_ANGLES_20 | c.CustomFlag.FRAME_CAM_ANGLE | c.CustomFlag.GYRO | c.CustomFlag.ACC
"""The driver's telemetry fields with 20-bit IMU angles, so finite differences are not quantization noise."""
_TELEMETRY_REQUEST = encode(Frame(Cmd.REALTIME_DATA_CUSTOM, rt.build_realtime_custom_request(SIM_FLAGS)))


class RealtimeGimbal:
    """The emulator of `protocol` in real time on that protocol's real transport (a pty; UDP for mavlink),
    driven through that protocol's real driver."""

    def __init__(self, config: EmulatorConfig, limits: MotionLimits, protocol: str = "simplebgc") -> None:
        self.protocol = protocol
        self.server = EmulatorService(protocol, config)
        self.clock = MonotonicClock()
        # Telemetry at every 80 Hz tick, as the docs say telemetry.jsonl has it.
        self._config = DriverConfig(limits=limits, loop="thread", telemetry_hz=TICK_HZ)
        self._driver: AnyGimbal | None = None
        self._start: float | None = None
        self._frames = 0
        self._samples: list[Telemetry] = []
        self._reader: asyncio.Task[None] | None = None
        self._command = (SpeedCommand(), -math.inf)
        self._stop = threading.Event()
        self._keepalive = threading.Thread(target=self._repeat_command, name="sim-keepalive", daemon=True)

    @property
    def driver(self) -> AnyGimbal:
        """The protocol's driver (after open())."""
        assert self._driver is not None, "open() first"
        return self._driver

    async def open(self) -> None:
        """Start the emulator's server, connect the driver and start collecting telemetry."""
        self._driver = make_gimbal(self.protocol, self.server.start(), self._config, self.clock)
        await self._driver.open()
        self._keepalive.start()
        self._reader = asyncio.get_running_loop().create_task(self._collect(), name="sim-telemetry")
        for _ in range(200):
            if self.driver.latest() is not None:
                break
            await asyncio.sleep(0.005)

    def elapsed(self) -> float:
        """Real seconds since the run began: since the first call (the loop's first frame)."""
        if self._start is None:
            self._start = self.clock.now()
        return self.clock.now() - self._start

    def set_speed(self, command: SpeedCommand) -> None:
        """Hand the speeds to the driver's control loop; they are repeated until MAX_COMMAND_AGE_S."""
        self._command = (command, self.clock.now())
        self.driver.set_speed(command)

    def latest(self) -> Telemetry:
        """The newest telemetry, with time counted from the start of the run."""
        sample = self.driver.latest()
        if sample is None:
            return Telemetry(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        return self._rebased(sample)

    async def advance(self, seconds: float, on_tick: TickHook | None = None) -> list[Telemetry]:
        """Sleep to the next frame boundary after now (frames that fell behind are skipped by the caller),
        calling `on_tick` on the 80 Hz tick boundaries on the way.

        The clock restarts after the first frame, so warm-up and enrollment do not count as lateness.
        """
        if self._frames == 0:
            self._start = self.clock.now() - seconds
        began = (self._frames) * seconds
        self._frames = max(self._frames + 1, math.ceil(self.elapsed() / seconds))
        end = self._frames * seconds
        tick = 1.0 / TICK_HZ
        if on_tick is not None:
            k = max(1, math.ceil((self.elapsed() - began) / tick))
            while began + k * tick < end - 0.5 * tick:
                await asyncio.sleep(max(0.0, began + k * tick - self.elapsed()))
                command = on_tick(self.elapsed() - began, self.latest())
                if command is not None:
                    self.set_speed(command)
                k = max(k + 1, math.ceil((self.elapsed() - began) / tick))
        await asyncio.sleep(max(0.0, end - self.elapsed()))
        samples, self._samples = self._samples, []
        return samples

    async def close(self) -> None:
        """Stop the driver (zero speed, release), the collector and the pty server."""
        self._stop.set()
        if self._keepalive.is_alive():
            self._keepalive.join()
        try:
            if self._driver is not None:
                await self._driver.close()
        finally:
            if self._reader is not None:
                self._reader.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await self._reader
            self.server.stop()

    def _repeat_command(self) -> None:
        # Perception runs on the event loop between frames; without this the driver's 100 ms
        # watchdog would stop the camera whenever a frame takes longer than that.
        while not self._stop.wait(1.0 / TICK_HZ):
            command, t = self._command
            if self.clock.now() - t <= MAX_COMMAND_AGE_S:
                self.driver.set_speed(command)

    def _rebased(self, sample: Telemetry) -> Telemetry:
        t = sample.t - (self._start if self._start is not None else sample.t)
        return Telemetry(t, sample.imu_angles, sample.joint_angles, sample.gyro, sample.acc)

    async def _collect(self) -> None:
        async for sample in self.driver.telemetry():
            if self._start is not None:
                self._samples.append(self._rebased(sample))
