"""The SimpleBGC driver over a real pseudo-terminal against the emulator (real time, generous tolerances)."""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
from collections.abc import AsyncIterator, Callable, Iterator
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.gimbal import commands as c
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import GimbalEvent, SpeedCommand
from lookout.gimbal.pty_server import PtyServer
from lookout.gimbal.safety import MotionLimits
from lookout.gimbal.simplebgc import DriverConfig, SimpleBGCGimbal

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def server() -> Iterator[PtyServer]:
    """An emulated board served in real time on a pty from a thread of this process."""
    with PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.005))) as srv:
        yield srv


async def _hold(gimbal: SimpleBGCGimbal, command: SpeedCommand, seconds: float) -> None:
    """Post `command` at 50 Hz for `seconds`, as the controller would."""
    loop = asyncio.get_running_loop()
    end = loop.time() + seconds
    while loop.time() < end:
        gimbal.set_speed(command)
        await asyncio.sleep(0.02)


async def _eventually(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while loop.time() < end:
        if predicate():
            return True
        await asyncio.sleep(0.02)
    return predicate()


async def _next_event(events: AsyncIterator[GimbalEvent], kind: str, timeout_s: float) -> GimbalEvent:
    async def find() -> GimbalEvent:
        async for event in events:
            if event.kind == kind:
                return event
        raise AssertionError(f"event stream ended before {kind!r}")

    return await asyncio.wait_for(find(), timeout_s)


def _yaw(srv: PtyServer) -> float:
    with srv.lock:
        return srv.emulator.joint_angles[2]


@pytest.mark.parametrize("loop", ["process", "thread", "asyncio"])
async def test_yaw_10dps_for_1s_moves_about_10deg(server: PtyServer, loop: str) -> None:
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(loop=loop))  # type: ignore[arg-type]
    await gimbal.open()
    try:
        assert gimbal.board is not None
        assert gimbal.board.firmware_str == "2.68b7"
        start = _yaw(server)
        await _hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0)
        await _hold(gimbal, SpeedCommand(), 0.3)
        moved = _yaw(server) - start
        latest = gimbal.latest()
    finally:
        await gimbal.close()
    assert 7.0 < moved < 13.0
    assert latest is not None
    assert latest.joint_angles[2] == pytest.approx(start + moved, abs=0.5)


async def test_watchdog_zeroes_speed_when_requests_stop(server: PtyServer) -> None:
    gimbal = SimpleBGCGimbal(server.path)
    events = gimbal.events()
    await gimbal.open()
    try:
        await _hold(gimbal, SpeedCommand(yaw_dps=30.0), 0.4)
        with server.lock:
            assert server.emulator.joint_speeds[2] > 20.0
        fired = await _next_event(events, "watchdog", 2.0)  # the host "stalls": no more requests
        assert "no fresh speed request" in fired.message
        assert await _eventually(lambda: abs(server.emulator.joint_speeds[2]) < 0.5, 2.0)
        still = _yaw(server)
        await asyncio.sleep(0.3)
        assert _yaw(server) == pytest.approx(still, abs=0.3)
        last = server.emulator.controls()[-1]
        assert last.yaw.mode == c.Mode.SPEED
        assert last.yaw.speed_dps == 0.0
    finally:
        await gimbal.close()


async def test_shutdown_sends_zero_speed_then_no_control(server: PtyServer) -> None:
    gimbal = SimpleBGCGimbal(server.path)
    await gimbal.open()
    await _hold(gimbal, SpeedCommand(yaw_dps=20.0, pitch_dps=-5.0), 0.3)
    gimbal.set_speed(SpeedCommand(yaw_dps=20.0))
    await gimbal.close()
    assert await _eventually(lambda: server.emulator.controls()[-1] == c.Control.release(), 2.0)
    *_, before, zero, release = server.emulator.controls()
    assert before.yaw.speed_dps > 0  # still moving right up to the end ...
    assert [a.mode for a in zero.axes] == [c.Mode.SPEED] * 3
    assert all(a.speed_dps == 0.0 for a in zero.axes)  # ... then zero speed ...
    assert all(a.mode == c.Mode.NO_CONTROL for a in release.axes)  # ... then control released


async def test_joint_limits_hold(server: PtyServer) -> None:
    limits = MotionLimits(joint_limits=(None, (-20.0, 20.0), (-15.0, 15.0)))
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(limits=limits))
    await gimbal.open()
    peak_yaw = peak_pitch = 0.0
    try:
        loop = asyncio.get_running_loop()
        end = loop.time() + 1.5
        while loop.time() < end:
            gimbal.set_speed(SpeedCommand(yaw_dps=120.0, pitch_dps=-90.0))
            with server.lock:
                _, pitch, yaw = server.emulator.joint_angles
            peak_yaw, peak_pitch = max(peak_yaw, yaw), min(peak_pitch, pitch)
            await asyncio.sleep(0.01)
    finally:
        await gimbal.close()
    assert 10.0 < peak_yaw <= 15.0
    assert -20.0 <= peak_pitch < -15.0


def _start_emulator(link: Path) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "lookout", "gimbal", "emulate", "--pty", "--link", str(link)],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert proc.stdout is not None
    first = proc.stdout.readline()
    assert first.startswith("PTY /dev/"), first
    assert os.path.realpath(link) == first.split()[1]
    return proc


@pytest.mark.slow
async def test_reconnects_after_the_emulator_is_killed_and_restarted(tmp_path: Path) -> None:
    link = tmp_path / "gimbal0"
    proc = _start_emulator(link)
    gimbal = SimpleBGCGimbal(str(link))
    events = gimbal.events()
    try:
        await gimbal.open()
        proc.kill()
        proc.wait()
        lost = await _next_event(events, "disconnected", 5.0)
        assert "reconnecting" in lost.message
        proc = _start_emulator(link)
        back = await _next_event(events, "reconnected", 10.0)
        assert "2.68b7" in back.message
        assert await _eventually(lambda: gimbal.latest() is not None and gimbal.connected, 3.0)
        await asyncio.sleep(0.3)  # fresh telemetry from the new board
        latest = gimbal.latest()
        assert latest is not None
        start = latest.joint_angles[2]
        await _hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.8)
        latest = gimbal.latest()
        assert latest is not None
        assert latest.joint_angles[2] - start > 8.0
    finally:
        await gimbal.close()
        proc.kill()
        proc.wait()


async def test_survives_a_noisy_line() -> None:
    config = EmulatorConfig(drop_rate=0.002, corrupt_rate=0.002, noise_deg=0.05, seed=5)
    with PtyServer(Emulator(config)) as srv:
        gimbal = SimpleBGCGimbal(srv.path, DriverConfig(retries=6))
        await gimbal.open()
        try:
            start = _yaw(srv)
            await _hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0)
            moved = _yaw(srv) - start
        finally:
            await gimbal.close()
        assert 5.0 < moved < 14.0
        assert gimbal.parser.stats.frames > 20


def test_cli_info_and_jog(server: PtyServer, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gimbal", "info", "--port", server.path]) == 0
    out = capsys.readouterr().out
    assert "firmware: 2.68b7" in out
    assert "joint angles" in out
    assert main(["gimbal", "jog", "--port", server.path, "--yaw", "20", "--seconds", "0.5"]) == 0
    assert "moved yaw +" in capsys.readouterr().out
    assert 6.0 < _yaw(server) < 14.0
    controls = server.emulator.controls()
    assert controls[-1] == c.Control.release()
    assert all(a.speed_dps == 0.0 for a in controls[-2].axes)


def test_cli_jog_without_port_is_a_clear_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["gimbal", "jog", "--port", str(tmp_path / "missing"), "--seconds", "0.1"]) == 1
    assert "cannot open" in capsys.readouterr().err
