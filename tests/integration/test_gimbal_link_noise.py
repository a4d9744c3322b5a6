"""Line noise over a real pty against the emulator: at connect, between replies and inside frames (seeded)."""

from __future__ import annotations

import asyncio
import math
import random
import time
from collections.abc import Callable

import pytest

from lookout.gimbal import realtime as rt
from lookout.gimbal.codec import Frame, encode_v1
from lookout.gimbal.commands import Cmd
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.pty_server import PtyServer
from lookout.gimbal.simplebgc import SimpleBGCGimbal
from tests.integration.gimbal_support import hold

LENIENT = {"watchdog_s": 0.4}
FALSE_HEADER = bytes((0x24, 0x00, 0xFF, 0xFF))  # '$', command 0, size 255, a matching header checksum


def _server() -> PtyServer:
    return PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.005)))


def _noise(rng: random.Random) -> bytes:
    """False headers claiming long frames, random bytes with start bytes in them, or a cut frame."""
    kind = rng.random()
    if kind < 0.5:
        cmd, size = rng.randrange(256), rng.randrange(150, 256)
        tail = bytes(rng.randrange(256) for _ in range(rng.randrange(6)))
        return bytes((0x24, cmd, size, (cmd + size) & 0xFF)) + tail
    if kind < 0.8:
        out = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 24)))
        out[rng.randrange(len(out))] = rng.choice((0x24, 0x3E))
        return bytes(out)
    cut = bytes((0x24, Cmd.REALTIME_DATA_CUSTOM, 26, (Cmd.REALTIME_DATA_CUSTOM + 26) & 0xFF))
    return cut + bytes(rng.randrange(256) for _ in range(rng.randrange(12)))


def _yaw(srv: PtyServer) -> float:
    with srv.lock:
        return srv.emulator.joint_angles[2]


async def test_a_false_header_before_the_board_info_reply_does_not_break_open() -> None:
    sent: list[int] = []

    def tamper(frame: Frame, data: bytes) -> bytes:
        sent.append(frame.cmd)
        return (
            FALSE_HEADER + data if frame.cmd == Cmd.BOARD_INFO and sent.count(Cmd.BOARD_INFO) == 1 else data
        )

    with _server() as srv:
        srv.emulator.tamper = tamper
        gimbal = SimpleBGCGimbal(srv.path, DriverConfig(**LENIENT))
        await gimbal.open()
        try:
            assert gimbal.board is not None
            assert gimbal.board.firmware_str == "2.68b7"
            assert sent.count(Cmd.BOARD_INFO) == 1  # answered on the first try
            assert gimbal.parser.stats.discarded_partial >= 1
        finally:
            await gimbal.close()


@pytest.mark.parametrize("seed", range(4))
async def test_seeded_noise_before_every_connect_reply_open_then_turns(seed: int) -> None:
    rng = random.Random(seed)
    handshake = 0

    def tamper(frame: Frame, data: bytes) -> bytes:
        nonlocal handshake
        if frame.cmd == Cmd.REALTIME_DATA_CUSTOM:
            return data
        handshake += 1
        return b"".join(_noise(rng) for _ in range(rng.randrange(1, 4))) + data

    with _server() as srv:
        srv.emulator.tamper = tamper
        gimbal = SimpleBGCGimbal(srv.path, DriverConfig(**LENIENT))
        await gimbal.open()
        try:
            start = _yaw(srv)
            await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.6)
            moved = _yaw(srv) - start
        finally:
            await gimbal.close()
        assert handshake >= 3  # BOARD_INFO, CONFIRM of CONTROL_CONFIG, CONFIRM of DATA_STREAM_INTERVAL
        assert moved > 6.0


class _Counting:
    """Noise between (or inside) streamed telemetry frames; notes when each frame it left whole went out."""

    def __init__(self, seed: int, rate: float, inside: bool) -> None:
        self.rng = random.Random(seed)
        self.rate, self.inside = rate, inside
        self.on = False
        self.sent: dict[float, float] = {}  # yaw in the frame -> perf_counter time it went out
        self.noisy = 0

    def __call__(self, frame: Frame, data: bytes) -> bytes:
        if not self.on or frame.cmd != Cmd.REALTIME_DATA_CUSTOM:
            return data
        noisy = self.rng.random() < self.rate
        self.noisy += noisy
        if noisy and self.inside:  # the frame itself is lost; none after it may be
            cut = self.rng.randrange(1, len(data))
            return data[:cut] + _noise(self.rng) + data[cut:]
        yaw = rt.parse_realtime_custom(frame.payload, rt.STREAM_FLAGS).frame_cam_angles[2]
        self.sent.setdefault(yaw, time.perf_counter())
        return _noise(self.rng) + data if noisy else data


async def _stream_with(tamper: _Counting, seconds: float) -> tuple[list[float], float]:
    """Each whole frame's delay to the driver (inf: never parsed) and the degrees moved, noisy streaming."""
    with _server() as srv:
        gimbal = SimpleBGCGimbal(srv.path, DriverConfig(**LENIENT))
        await gimbal.open()
        samples = gimbal.telemetry()
        arrived: dict[float, float] = {}

        async def collect() -> None:
            async for sample in samples:
                arrived.setdefault(sample.joint_angles[2], sample.t)

        collector = asyncio.create_task(collect())
        try:
            with srv.lock:
                srv.emulator.tamper = tamper
                tamper.on = True
            start = _yaw(srv)
            await hold(gimbal, SpeedCommand(yaw_dps=10.0), seconds)
            with srv.lock:
                tamper.on = False
            await hold(gimbal, SpeedCommand(yaw_dps=10.0), 0.3)  # what was sent while noisy arrives
            moved = _yaw(srv) - start
        finally:
            collector.cancel()
            await gimbal.close()
    delays = [arrived.get(yaw, math.inf) - t for yaw, t in tamper.sent.items()]
    return delays, moved


# A header claiming up to 255 bytes held the frames behind it until that many bytes had come (up to 8
# telemetry frames, 160 ms at 50 Hz): 12-45 % of the frames came over 50 ms late. Now they pass at once
# (none late on a quiet run); the bound leaves room for a loaded machine's event-loop hiccups.
LATE_S = 0.05


@pytest.mark.parametrize("seed", range(3))
async def test_seeded_noise_between_telemetry_frames_delays_and_loses_none(seed: int) -> None:
    tamper = _Counting(seed, rate=0.3, inside=False)
    delays, moved = await _stream_with(tamper, 1.5)
    assert tamper.noisy >= 10
    assert len(delays) >= 40
    assert math.inf not in delays, "a whole telemetry frame was lost to noise between frames"
    late = sum(d > LATE_S for d in delays)
    assert late <= len(delays) // 10, f"{late} of {len(delays)} frames came over {LATE_S * 1000:.0f} ms late"
    assert 8.0 < moved < 22.0


@pytest.mark.parametrize("seed", range(3))
async def test_seeded_noise_inside_frames_loses_only_those_frames(seed: int) -> None:
    tamper = _Counting(seed + 100, rate=0.2, inside=True)
    delays, moved = await _stream_with(tamper, 1.5)
    assert tamper.noisy >= 6
    assert math.inf not in delays, "a whole frame was lost behind a cut one"
    late = sum(d > LATE_S for d in delays)
    assert late <= len(delays) // 10, f"{late} of {len(delays)} frames came over {LATE_S * 1000:.0f} ms late"
    assert 8.0 < moved < 22.0


def _fake_v1(yaw_deg: float) -> bytes:
    data = rt.RealtimeData(imu_angles=(0.0, 0.0, yaw_deg), frame_cam_angles=(0.0, 0.0, yaw_deg))
    return encode_v1(Cmd.REALTIME_DATA_CUSTOM, rt.build_realtime_custom(data, rt.STREAM_FLAGS))


async def _max_yaw_seen(config: DriverConfig, tamper: Callable[[Frame, bytes], bytes]) -> float:
    with _server() as srv:
        gimbal = SimpleBGCGimbal(srv.path, config)
        await gimbal.open()
        samples = gimbal.telemetry()
        try:
            srv.emulator.tamper = tamper
            seen = 0.0
            for _ in range(40):
                sample = await asyncio.wait_for(anext(samples), 2.0)
                seen = max(seen, abs(sample.joint_angles[2]))
        finally:
            await gimbal.close()
    return seen


async def test_v1_frames_are_refused_unless_configured() -> None:
    def tamper(frame: Frame, data: bytes) -> bytes:
        return data + _fake_v1(90.0) if frame.cmd == Cmd.REALTIME_DATA_CUSTOM else data

    assert await _max_yaw_seen(DriverConfig(**LENIENT), tamper) < 1.0  # the still board, never the fake
    assert await _max_yaw_seen(DriverConfig(accept_v1=True, **LENIENT), tamper) == pytest.approx(
        90.0, abs=0.1
    )
