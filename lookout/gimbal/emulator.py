"""A software SimpleBGC board: per-axis dynamics advanced by explicit steps, in-process or on a pty."""

from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from lookout.errors import GimbalProtocolError
from lookout.gimbal import commands as c
from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import Frame, FrameParser, encode
from lookout.gimbal.commands import Cmd, Mode, ModeFlag, Vec3

Limits = tuple[float, float]


@dataclass(frozen=True, slots=True)
class EmulatorConfig:
    """Board model parameters; axes in roll, pitch, yaw order, degrees and seconds."""

    tau_s: float = 0.05  # first-order time constant of the speed response
    accel_limit_dps2: float = 1500.0
    latency_s: float = 0.005  # from a command's last byte to its effect
    joint_limits: tuple[Limits, Limits, Limits] = ((-45.0, 45.0), (-90.0, 60.0), (-165.0, 165.0))
    start_joint_angles: Vec3 = (0.0, 0.0, 0.0)
    frame_angles: Vec3 = (0.0, 0.0, 0.0)  # orientation of the handle; IMU = frame + joint
    noise_deg: float = 0.0  # standard deviation of IMU angle noise (gyro noise is 10x this in deg/s)
    drop_rate: float = 0.0  # probability of dropping each byte, both directions
    corrupt_rate: float = 0.0  # probability of flipping bits in each byte, both directions
    seed: int | None = 0
    board_ver: int = 30
    firmware: int = 2687
    angle_gain: float = 4.0  # 1/s, ANGLE-mode approach gain
    default_angle_speed_dps: float = 60.0
    log_size: int = 20000


@dataclass(slots=True)
class _Axis:
    angle: float = 0.0
    speed: float = 0.0
    mode: Mode = Mode.NO_CONTROL
    cmd_speed: float = 0.0
    target: float = 0.0
    nominal: float = 0.0


@dataclass(slots=True)
class _Stream:
    cmd: int = 0
    period_s: float = 0.0
    flags: c.CustomFlag = c.CustomFlag.NONE
    next_t: float = 0.0


@dataclass(slots=True)
class EmulatorStats:
    """What the emulated board counted."""

    frames_in: int = 0
    controls: int = 0
    watchdog_trips: int = 0
    bytes_dropped: int = 0
    bytes_corrupted: int = 0


class Emulator:
    """A SimpleBGC board model advanced only by `step(dt)`: feed it host bytes, read its reply bytes."""

    SUBSTEP_S = 0.001
    TURNING_DPS = 0.5

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        self.config = config or EmulatorConfig()
        self.t = 0.0
        self.axes = [_Axis(angle=a) for a in self.config.start_joint_angles]
        self.motors_on = True
        self.control_config = c.ControlConfig(no_confirm=False)
        self.stats = EmulatorStats()
        self.received: deque[tuple[float, Frame]] = deque(maxlen=self.config.log_size)
        self._rng = random.Random(self.config.seed)
        self._parser = FrameParser()
        self._inbox: deque[tuple[float, Frame]] = deque()
        self._out = bytearray()
        self._stream = _Stream()
        self._last_control_t = 0.0
        self._auto_task_pending = False
        self.tamper: Callable[[Frame, bytes], bytes] | None = None  # rewrites each reply's bytes (tests)
        self.driven_until = -math.inf  # the last time the board drove any axis at a nonzero speed
        self.turning_until = -math.inf  # the last time any axis turned faster than TURNING_DPS

    # ------------------------------------------------------------ host side

    def feed(self, data: bytes) -> None:
        """Bytes from the host; they take effect `latency_s` after the current time."""
        for frame in self._parser.feed(self._faults(data)):
            self._inbox.append((self.t + self.config.latency_s, frame))

    def read(self) -> bytes:
        """Every byte the board has sent since the last read."""
        out = bytes(self._out)
        self._out.clear()
        return out

    def apply(self, control: c.Control) -> None:
        """Take `control` now, as a CONTROL off the wire (for other protocols' emulators on this model)."""
        self._apply_control(control)

    def step(self, dt: float) -> None:
        """Advance the board by `dt` seconds: commands, dynamics, watchdog and streamed telemetry."""
        end = self.t + max(0.0, dt)
        while self.t < end - 1e-12:
            h = min(self.SUBSTEP_S, end - self.t)
            while self._inbox and self._inbox[0][0] <= self.t + h:
                self._handle(self._inbox.popleft()[1])
            self._watchdog()
            if self.motors_on and any(self._desired(a) != 0.0 for a in self.axes):
                self.driven_until = self.t
            self._dynamics(h)
            self.t += h
            if any(abs(a.speed) > self.TURNING_DPS for a in self.axes):
                self.turning_until = self.t
            self._emit_stream()

    # ------------------------------------------------------------ state

    @property
    def joint_angles(self) -> Vec3:
        """Encoder angles, roll, pitch, yaw (deg)."""
        return (self.axes[0].angle, self.axes[1].angle, self.axes[2].angle)

    @property
    def joint_speeds(self) -> Vec3:
        """Actual axis speeds, roll, pitch, yaw (deg/s)."""
        return (self.axes[0].speed, self.axes[1].speed, self.axes[2].speed)

    @property
    def target_speeds(self) -> Vec3:
        """The speeds the board is driving each axis toward, roll, pitch, yaw (deg/s; 0 under NO_CONTROL)."""
        return (self._desired(self.axes[0]), self._desired(self.axes[1]), self._desired(self.axes[2]))

    def controls(self) -> list[c.Control]:
        """Every CONTROL received, oldest first (bounded by log_size)."""
        return [c.parse_control(f.payload) for _, f in self.received if f.cmd == Cmd.CONTROL]

    def realtime(self) -> rt.RealtimeData:
        """The board's current telemetry, with sensor noise."""
        n = self.config.noise_deg
        frame = self.config.frame_angles
        imu = tuple(frame[i] + a.angle + self._rng.gauss(0.0, n) * (n > 0) for i, a in enumerate(self.axes))
        gyro = tuple(a.speed + self._rng.gauss(0.0, 10 * n) * (n > 0) for a in self.axes)
        roll, pitch = math.radians(imu[0]), math.radians(imu[1])
        acc = (-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch))
        targets = tuple(a.target if a.mode == Mode.ANGLE else a.angle for a in self.axes)
        return rt.RealtimeData(
            imu_angles=imu,  # type: ignore[arg-type]
            target_angles=targets,  # type: ignore[arg-type]
            target_speed=tuple(self._desired(a) for a in self.axes),  # type: ignore[arg-type]
            frame_cam_angles=self.joint_angles,
            gyro=gyro,  # type: ignore[arg-type]
            acc=acc,
            frame_cam_rate=self.joint_speeds,
            frame_imu_angles=frame,
            timestamp_ms=int(self.t * 1000) & 0xFFFF,
            serial_errors=min(0xFFFF, self._parser.stats.errors),
            cycle_time_us=800,
            battery_v=16.8,
            motors_on=self.motors_on,
            motor_power=(80, 80, 80) if self.motors_on else (0, 0, 0),
            current_ma=900 if self.motors_on else 50,
        )

    # ------------------------------------------------------------ internals

    def _faults(self, data: bytes) -> bytes:
        cfg = self.config
        if cfg.drop_rate <= 0 and cfg.corrupt_rate <= 0:
            return data
        out = bytearray()
        for byte in data:
            if self._rng.random() < cfg.drop_rate:
                self.stats.bytes_dropped += 1
                continue
            if self._rng.random() < cfg.corrupt_rate:
                self.stats.bytes_corrupted += 1
                byte ^= self._rng.randrange(1, 256)
            out.append(byte)
        return bytes(out)

    def _send(self, cmd: int, payload: bytes, version: int = 2) -> None:
        frame = Frame(cmd, payload, version)
        data = encode(frame)
        if self.tamper is not None:
            data = self.tamper(frame, data)
        self._out += self._faults(data)

    def _reply_error(self, request: Frame, code: c.ErrorCode) -> None:
        self._send(
            Cmd.ERROR, c.build_error(c.BoardErrorReply(code, bytes((request.cmd, 0, 0, 0)))), request.version
        )

    def _confirm(self, request: Frame, data: int | None = None) -> None:
        self._send(Cmd.CONFIRM, c.build_confirm(c.Confirm(request.cmd, data)), request.version)

    def _handle(self, frame: Frame) -> None:
        self.stats.frames_in += 1
        self.received.append((self.t, frame))
        try:
            self._dispatch(frame)
        except GimbalProtocolError:
            self._reply_error(frame, c.ErrorCode.WRONG_PARAMS)

    def _dispatch(self, frame: Frame) -> None:
        cmd, payload, v = frame.cmd, frame.payload, frame.version
        if cmd == Cmd.CONTROL:
            self._apply_control(c.parse_control(payload))
            if not self.control_config.no_confirm:
                self._confirm(frame)
        elif cmd == Cmd.CONTROL_CONFIG:
            self.control_config = c.parse_control_config(payload)
            self._confirm(frame)
        elif cmd == Cmd.BOARD_INFO:
            info = c.BoardInfo(self.config.board_ver, self.config.firmware, 0b101, self.config.firmware)
            self._send(Cmd.BOARD_INFO, c.build_board_info(info), v)
        elif cmd == Cmd.DATA_STREAM_INTERVAL:
            self._configure_stream(frame, rt.parse_stream_interval(payload))
        elif cmd == Cmd.REALTIME_DATA_4:
            self._send(Cmd.REALTIME_DATA_4, rt.build_realtime_data_4(self.realtime()), v)
        elif cmd == Cmd.REALTIME_DATA_3:
            self._send(Cmd.REALTIME_DATA_3, rt.build_realtime_data_4(self.realtime())[:63], v)
        elif cmd == Cmd.REALTIME_DATA_CUSTOM:
            flags = rt.parse_realtime_custom_request(payload)
            self._send(Cmd.REALTIME_DATA_CUSTOM, rt.build_realtime_custom(self.realtime(), flags), v)
        elif cmd == Cmd.GET_ANGLES:
            data = self.realtime()
            speeds = tuple(self._desired(a) for a in self.axes)
            angles = rt.Angles(data.imu_angles, data.target_angles, speeds)  # type: ignore[arg-type]
            self._send(Cmd.GET_ANGLES, rt.build_angles(angles), v)
        elif cmd == Cmd.MOTORS_ON:
            self.motors_on = True
            self._confirm(frame)
        elif cmd == Cmd.MOTORS_OFF:
            c.parse_motors_off(payload)
            self.motors_on = False
            for axis in self.axes:
                axis.speed = 0.0
            self._confirm(frame)
        else:
            self._reply_error(frame, c.ErrorCode.UNKNOWN_COMMAND)

    def _configure_stream(self, frame: Frame, stream: rt.StreamInterval) -> None:
        streamable = (Cmd.REALTIME_DATA_3, Cmd.REALTIME_DATA_4, Cmd.REALTIME_DATA_CUSTOM, Cmd.GET_ANGLES)
        if stream.cmd not in streamable:
            self._reply_error(frame, c.ErrorCode.NOT_SUPPORTED)
            return
        rt.custom_size(stream.custom_flags)  # rejects unknown fields
        period = 0.0008 if stream.interval_ms == 1 else stream.interval_ms / 1000.0
        self._stream = _Stream(stream.cmd, period, stream.custom_flags, self.t + period)
        self._confirm(frame)

    def _emit_stream(self) -> None:
        s = self._stream
        if s.period_s <= 0 or self.t + 1e-9 < s.next_t:
            return
        s.next_t = max(s.next_t + s.period_s, self.t)
        self._dispatch(
            Frame(
                s.cmd, rt.build_realtime_custom_request(s.flags) if s.cmd == Cmd.REALTIME_DATA_CUSTOM else b""
            )
        )

    def _apply_control(self, control: c.Control) -> None:
        self.stats.controls += 1
        self._last_control_t = self.t
        self._auto_task_pending = False
        for axis, ac in zip(self.axes, control.axes, strict=True):
            if ac.mode == Mode.IGNORE:
                continue
            axis.mode = ac.mode
            axis.cmd_speed = max(-c.MAX_SPEED_DPS, min(c.MAX_SPEED_DPS, ac.speed_dps))
            axis.target = ac.angle_deg
            axis.nominal = abs(ac.speed_dps) or self.config.default_angle_speed_dps
            if ac.mode == Mode.ANGLE and ac.flags & ModeFlag.AUTO_TASK:
                self._auto_task_pending = True

    def _watchdog(self) -> None:
        timeout = self.control_config.timeout_ms / 1000.0
        if timeout <= 0 or self.t - self._last_control_t <= timeout:
            return
        if any(a.mode != Mode.NO_CONTROL and (a.mode != Mode.SPEED or a.cmd_speed) for a in self.axes):
            self.stats.watchdog_trips += 1
            for axis in self.axes:
                axis.mode, axis.cmd_speed = Mode.SPEED, 0.0

    def _desired(self, axis: _Axis) -> float:
        if axis.mode == Mode.SPEED:
            return axis.cmd_speed
        if axis.mode == Mode.ANGLE:
            v = self.config.angle_gain * (axis.target - axis.angle)
            return max(-axis.nominal, min(axis.nominal, v))
        return 0.0

    def _dynamics(self, h: float) -> None:
        cfg = self.config
        for axis, (lo, hi) in zip(self.axes, cfg.joint_limits, strict=True):
            desired = self._desired(axis) if self.motors_on else 0.0
            change = (
                (desired - axis.speed) * (1.0 - math.exp(-h / cfg.tau_s))
                if cfg.tau_s > 0
                else desired - axis.speed
            )
            limit = cfg.accel_limit_dps2 * h
            axis.speed += max(-limit, min(limit, change))
            axis.angle += axis.speed * h
            if axis.angle > hi or axis.angle < lo:
                axis.angle = min(hi, max(lo, axis.angle))
                axis.speed = 0.0
        if self._auto_task_pending and all(
            abs(a.target - a.angle) < 1.0 for a in self.axes if a.mode == Mode.ANGLE
        ):
            self._auto_task_pending = False
            self._send(Cmd.CONFIRM, c.build_confirm(c.Confirm(Cmd.CONTROL, 1)))


class ModelFront:
    """Another protocol's gimbal on this board model: its clock, joint angles and steps are the model's,
    and a speed it took holds `hold_ms` without a new one (the model's CONTROL timeout)."""

    def __init__(self, config: EmulatorConfig | None, hold_ms: int) -> None:
        self.model = Emulator(config or EmulatorConfig())
        self.model.control_config = c.ControlConfig(timeout_ms=hold_ms)

    @property
    def t(self) -> float:
        """The model's time (s)."""
        return self.model.t

    @property
    def joint_angles(self) -> Vec3:
        """Encoder angles, roll, pitch, yaw (deg)."""
        return self.model.joint_angles

    def step(self, dt: float) -> None:
        """Advance the gimbal by `dt` seconds."""
        self.model.step(dt)
