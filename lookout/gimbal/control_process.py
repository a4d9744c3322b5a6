"""The control loop in its own process: its own GIL and real-time priority, fed through shared memory.

A GIL-holding thread that the OS preempts (a loaded machine) blocks every other thread of its
process for milliseconds; a separate process cannot be blocked that way, and it stops the gimbal
by itself when the host process stalls or dies.
"""

from __future__ import annotations

import contextlib
import json
import mmap
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lookout.gimbal import commands as c
from lookout.gimbal.codec import encode_v2
from lookout.gimbal.commands import Cmd, Vec3
from lookout.gimbal.failsafe import CHECK_ALLOWANCE_PERIODS, AwakeSilence
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.gimbal.safety import ControlStep
from lookout.gimbal.ticker import TickStats, run_ticks, set_realtime
from lookout.gimbal.wire import write_all

if TYPE_CHECKING:
    from lookout.gimbal.driver_config import DriverConfig

_REQ, _TEL, _HOME, _CTRL, _HOST_BEAT, _CONTROL_BEAT = 0, 6, 12, 18, 21, 22
_SIZE = 23


class SharedState:
    """Seqlocked float64 slots shared with the control process: request, telemetry, homing, flags."""

    SIZE_BYTES = 8 * _SIZE

    def __init__(self, buffer: mmap.mmap) -> None:
        self._mmap = buffer
        self.array = memoryview(buffer).cast("d")
        self._last: dict[int, list[float]] = {}

    @classmethod
    def create(cls) -> tuple[SharedState, int]:
        """A new zeroed state in an anonymous memory file; returns it and the file's descriptor."""
        fd = os.memfd_create("lookout-gimbal-control", 0)
        os.ftruncate(fd, cls.SIZE_BYTES)
        return cls(mmap.mmap(fd, cls.SIZE_BYTES)), fd

    @classmethod
    def attach(cls, fd: int) -> SharedState:
        """The state behind a descriptor inherited from the parent."""
        return cls(mmap.mmap(fd, cls.SIZE_BYTES))

    def _put(self, base: int, values: tuple[float, ...]) -> None:
        a = self.array
        a[base] += 1.0  # odd: a write is in progress
        for k, value in enumerate(values):
            a[base + 1 + k] = value
        a[base] += 1.0

    def _get(self, base: int, n: int) -> list[float]:
        a = self.array
        for _ in range(64):
            seq = a[base]
            values = [float(v) for v in a[base + 1 : base + 1 + n].tolist()]
            if seq == a[base] and int(seq) % 2 == 0:
                self._last[base] = values
                return values
        # The writer was preempted mid-write; never spin on it (a real-time reader could starve it).
        return self._last.get(base, [0.0] * n)

    def post_request(self, command: SpeedCommand, t: float) -> None:
        """Publish the newest speed request, made at monotonic time `t`."""
        self._put(_REQ, (1.0, t, command.roll_dps, command.pitch_dps, command.yaw_dps))

    def request(self) -> tuple[SpeedCommand, float] | None:
        """The newest request and its time, if any."""
        has, t, roll, pitch, yaw = self._get(_REQ, 5)
        return (SpeedCommand(yaw, pitch, roll), t) if has else None

    def post_telemetry(self, t: float, joints: Vec3) -> None:
        """Publish the newest joint angles (LookOut signs) received at monotonic time `t`."""
        self._put(_TEL, (1.0, t, *joints))

    def telemetry(self) -> Telemetry | None:
        """The newest joint angles as a Telemetry sample (IMU fields mirror the joints)."""
        has, t, r, p, y = self._get(_TEL, 5)
        return Telemetry(t, (r, p, y), (r, p, y)) if has else None

    def set_homing(self, angles: Vec3 | None, speed_dps: float = 0.0) -> None:
        """Run an ANGLE-mode move to board `angles` instead of speeds, or stop doing so (None)."""
        self._put(_HOME, (1.0, *angles, speed_dps) if angles else (0.0, 0.0, 0.0, 0.0, 0.0))

    def set_released(self, released: bool) -> None:
        """Send NO_CONTROL (the board's own control) instead of speeds, or stop doing so."""
        self._put(_HOME, (2.0 if released else 0.0, 0.0, 0.0, 0.0, 0.0))

    def homing(self) -> c.Control | None:
        """The homing (or release) CONTROL to send, if one runs."""
        active, r, p, y, speed = self._get(_HOME, 5)
        if active == 2.0:
            return c.Control.release()
        return c.Control.angles(r, p, y, speed) if active else None

    def set_link(self, connected: bool) -> None:
        """The port was (re)opened or lost: the control process reopens its own descriptor."""
        a = self.array
        a[_CTRL + 1] += 1.0
        a[_CTRL + 2] = 1.0 if connected else 0.0

    def link(self) -> tuple[int, bool]:
        """(generation, connected)."""
        return int(self.array[_CTRL + 1]), bool(self.array[_CTRL + 2])

    def beat_host(self, t: float) -> None:
        """The host is alive at monotonic time `t` (one aligned 8-byte store: no seqlock needed)."""
        self.array[_HOST_BEAT] = t

    def host_beat(self) -> float:
        """When the host last said it was alive (0 = never)."""
        return float(self.array[_HOST_BEAT])

    def beat_control(self, t: float) -> None:
        """The control process ticked at monotonic time `t`."""
        self.array[_CONTROL_BEAT] = t

    def control_beat(self) -> float:
        """When the control process last ticked (0 = never)."""
        return float(self.array[_CONTROL_BEAT])

    def stop(self) -> None:
        """Ask the control process to end."""
        self.array[_CTRL] = 1.0

    @property
    def stopping(self) -> bool:
        """True once stop() was called."""
        return bool(self.array[_CTRL])


class ControlProcess:
    """Starts and stops the control process; events and final tick times come back over a pipe."""

    def __init__(self, port: str, config: DriverConfig) -> None:
        self.shared, self._memfd = SharedState.create()
        self.shared.beat_host(time.monotonic())  # the child checks the host's heartbeat from its first tick
        self.stats = TickStats(1.0 / config.control_hz)
        self.realtime = False
        self.ended = False  # the pipe closed: the process exited or died
        self.fileno, self._child_w = os.pipe()
        os.set_blocking(self.fileno, False)
        self._buf = b""
        root = str(Path(__file__).resolve().parents[2])
        env = dict(
            os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        )
        args = [str(self._memfd), str(self._child_w), str(os.getpid()), port]
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "lookout.gimbal.control_process", *args],
            stdin=subprocess.PIPE,
            pass_fds=(self._memfd, self._child_w),
            env=env,
        )
        os.close(self._child_w)
        assert self._proc.stdin is not None
        self._proc.stdin.write(pickle.dumps(config))
        self._proc.stdin.close()

    @property
    def pid(self) -> int:
        """The control process's id."""
        return self._proc.pid

    def receive(self) -> list[tuple[str, Any]]:
        """Every message waiting on the pipe: ('ready', realtime), ('event', kind), ('stats', n)."""
        while not self.ended:
            try:
                chunk = os.read(self.fileno, 65536)
            except BlockingIOError:
                break
            except OSError:
                chunk = b""
            if not chunk:
                self.ended = True
                break
            self._buf += chunk
        *lines, self._buf = self._buf.split(b"\n")
        messages: list[tuple[str, Any]] = []
        for line in lines:
            kind, value = json.loads(line)
            if kind == "ready":
                self.realtime = bool(value)
            elif kind == "stats":
                self.stats.extend(value[0])
                self.stats.skipped += value[1]
            messages.append((kind, value))
        return messages

    def stop(self, timeout_s: float = 2.0) -> None:
        """Ask the process to end and wait for it (blocking); kill it if it does not."""
        self.shared.stop()
        os.set_blocking(self.fileno, True)
        self.receive()  # reads to end of file: the final stats may exceed the pipe's buffer
        try:
            self._proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(timeout_s)
        os.close(self.fileno)
        os.close(self._memfd)


def _child_main(memfd: int, pipe_w: int, parent_pid: int, port: str, config: DriverConfig) -> None:
    shared = SharedState.attach(memfd)
    step = ControlStep(
        config.limits, config.watchdog_s, config.telemetry_timeout_s, config.signs, config.high_res_speed
    )
    stats = TickStats(1.0 / config.control_hz)
    state = {"fd": -1, "generation": -1, "since_open": 0}
    said = {"cut": -1e9}  # when a cut-short frame was last reported
    out = os.fdopen(pipe_w, "w", buffering=1)

    def send(kind: str, value: Any) -> None:
        out.write(json.dumps([kind, value]) + "\n")

    def write(payload: bytes) -> None:
        if state["fd"] < 0:
            return
        frame = encode_v2(Cmd.CONTROL, payload)
        try:
            sent = write_all(state["fd"], frame)
        except OSError:
            os.close(state["fd"])
            state["fd"] = -1
            return
        if 0 < sent < len(frame):  # nothing sent: the next tick resends; a cut frame must be said
            now = time.monotonic()
            if now - said["cut"] >= 5.0:
                said["cut"] = now
                send("event", "link_write_failed")

    def relink() -> None:
        generation, connected = shared.link()
        state["since_open"] += 1
        retry = connected and state["fd"] < 0 and state["since_open"] >= 40  # every 0.5 s while lost
        if generation == state["generation"] and not retry:
            return
        state["since_open"] = 0
        if state["fd"] >= 0:
            os.close(state["fd"])
            state["fd"] = -1
        if generation != state["generation"]:
            state["generation"] = generation
            step.core.reset()
        if connected:
            with contextlib.suppress(OSError):
                state["fd"] = os.open(port, os.O_WRONLY | os.O_NOCTTY | os.O_NONBLOCK)

    # Only time this process was awake counts against the host: a pause of ours is not the host's stall.
    host = AwakeSilence(time.monotonic(), CHECK_ALLOWANCE_PERIODS / config.control_hz)
    host_lost = {"now": False}
    zero, release = c.build_control(c.Control.speeds(0.0, 0.0, 0.0)), c.build_control(c.Control.release())

    def tick() -> bool:
        if os.getppid() != parent_pid:  # the host died: stop and release the gimbal ourselves
            write(zero)
            write(release)
            return False
        now = time.monotonic()
        shared.beat_control(now)
        relink()
        lost = host.check(now, shared.host_beat()) > config.host_timeout_s
        if lost and not host_lost["now"]:  # the host hung (stopped, or its event loop blocked)
            send("event", "host_stalled")
            write(zero)
        elif host_lost["now"] and not lost:
            send("event", "host_recovered")
            step.core.reset()
        host_lost["now"] = lost
        if lost:
            stats.record(time.perf_counter())
            write(release)
            return True
        request = shared.request()
        if request is not None:
            step.core.request(*request)
        payload, events = step.payload(now, shared.telemetry(), shared.homing())
        for kind in events:
            send("event", kind)
        stats.record(time.perf_counter())
        write(payload)
        return True

    realtime = set_realtime(config.rt_priority) if config.rt_priority is not None else False
    send("ready", realtime)
    try:
        run_ticks(1.0 / config.control_hz, tick, config.spin_s, None, lambda: shared.stopping)
    finally:
        if state["fd"] >= 0:
            os.close(state["fd"])
        with contextlib.suppress(OSError):
            send("stats", [stats.times.tolist(), stats.skipped])
            out.close()


if __name__ == "__main__":
    _child_main(
        int(sys.argv[1]),
        int(sys.argv[2]),
        int(sys.argv[3]),
        sys.argv[4],
        pickle.loads(sys.stdin.buffer.read()),
    )
