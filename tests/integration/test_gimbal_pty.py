"""The SimpleBGC driver over a real pseudo-terminal against the emulator (real time, generous tolerances)."""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.gimbal import commands as c
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.pty_server import PtyServer
from lookout.gimbal.safety import MotionLimits
from lookout.gimbal.simplebgc import SimpleBGCGimbal
from tests.integration.gimbal_support import eventually, hold, next_event

REPO = Path(__file__).resolve().parents[2]
# Motion tests that do not test the watchdog give a loaded CI machine's event loop more slack.
LENIENT = {"watchdog_s": 0.4}


@pytest.fixture
def server() -> Iterator[PtyServer]:
    """An emulated board served in real time on a pty from a thread of this process."""
    with PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.005))) as srv:
        yield srv


def _controls(srv: PtyServer) -> list[c.Control]:
    with srv.lock:
        return srv.emulator.controls()


def _yaw(srv: PtyServer) -> float:
    with srv.lock:
        return srv.emulator.joint_angles[2]


@pytest.mark.parametrize("loop", ["process", "thread", "asyncio"])
async def test_yaw_10dps_for_1s_moves_about_10deg(server: PtyServer, loop: str) -> None:
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(loop=loop, **LENIENT))  # type: ignore[arg-type]
    await gimbal.open()
    try:
        assert gimbal.board is not None
        assert gimbal.board.firmware_str == "2.68b7"
        start = _yaw(server)
        await hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0)
        await hold(gimbal, SpeedCommand(), 0.3)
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
        await hold(gimbal, SpeedCommand(yaw_dps=30.0), 0.4)
        with server.lock:
            assert server.emulator.joint_speeds[2] > 20.0
        fired = await next_event(events, "watchdog", 2.0)  # the host "stalls": no more requests
        assert "no fresh speed request" in fired.message
        assert await eventually(lambda: abs(server.emulator.joint_speeds[2]) < 0.5, 2.0)
        still = _yaw(server)
        await asyncio.sleep(0.3)
        assert _yaw(server) == pytest.approx(still, abs=0.3)
        last = _controls(server)[-1]
        assert last.yaw.mode == c.Mode.SPEED
        assert last.yaw.speed_dps == 0.0
    finally:
        await gimbal.close()


async def test_shutdown_sends_zero_speed_then_no_control(server: PtyServer) -> None:
    gimbal = SimpleBGCGimbal(server.path)
    await gimbal.open()
    await hold(gimbal, SpeedCommand(yaw_dps=20.0, pitch_dps=-5.0), 0.3)
    gimbal.set_speed(SpeedCommand(yaw_dps=20.0))
    await gimbal.close()
    assert await eventually(lambda: _controls(server)[-1] == c.Control.release(), 2.0)
    *earlier, zero, release = _controls(server)
    assert any(cmd.yaw.speed_dps > 0 for cmd in earlier[-20:])  # moving right up to the end ...
    assert [a.mode for a in zero.axes] == [c.Mode.SPEED] * 3
    assert all(a.speed_dps == 0.0 for a in zero.axes)  # ... then zero speed ...
    assert all(a.mode == c.Mode.NO_CONTROL for a in release.axes)  # ... then control released


async def test_joint_limits_hold(server: PtyServer) -> None:
    limits = MotionLimits(joint_limits=(None, (-20.0, 20.0), (-15.0, 15.0)))
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(limits=limits, **LENIENT))
    await gimbal.open()
    peak_yaw = peak_pitch = 0.0
    try:
        loop = asyncio.get_running_loop()
        end = loop.time() + 2.0
        while loop.time() < end:
            gimbal.set_speed(SpeedCommand(yaw_dps=120.0, pitch_dps=-90.0))
            with server.lock:
                _, pitch, yaw = server.emulator.joint_angles
            peak_yaw, peak_pitch = max(peak_yaw, yaw), min(peak_pitch, pitch)
            await asyncio.sleep(0.01)
    finally:
        await gimbal.close()
    assert 5.0 < peak_yaw <= 15.0  # got near the limit, never past it
    assert -20.0 <= peak_pitch < -10.0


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
    gimbal = SimpleBGCGimbal(str(link), DriverConfig(**LENIENT))
    events = gimbal.events()
    try:
        await gimbal.open()
        proc.kill()
        proc.wait()
        lost = await next_event(events, "disconnected", 5.0)
        assert "reconnecting" in lost.message
        proc = _start_emulator(link)
        back = await next_event(events, "reconnected", 10.0)
        assert "2.68b7" in back.message
        samples = gimbal.telemetry()
        for _ in range(5):  # fresh telemetry from the new board
            await asyncio.wait_for(anext(samples), 5.0)
        latest = gimbal.latest()
        assert latest is not None
        start = latest.joint_angles[2]
        await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.8)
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
        gimbal = SimpleBGCGimbal(srv.path, DriverConfig(retries=6, **LENIENT))
        await gimbal.open()
        try:
            start = _yaw(srv)
            await hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0)
            moved = _yaw(srv) - start
        finally:
            await gimbal.close()
        assert 5.0 < moved < 14.0
        assert gimbal.parser.stats.frames > 20


def test_cli_info_and_jog(
    server: PtyServer, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("LOOKOUT_GIMBAL__WATCHDOG_MS", "400")
    assert main(["gimbal", "info", "--port", server.path]) == 0
    out = capsys.readouterr().out
    assert "firmware: 2.68b7" in out
    assert "joint angles" in out
    assert main(["gimbal", "jog", "--port", server.path, "--yaw", "20", "--seconds", "0.5"]) == 0
    assert "moved yaw +" in capsys.readouterr().out
    assert 6.0 < _yaw(server) < 14.0
    for _ in range(50):  # the emulator may not have read the last frames yet
        if _controls(server)[-1] == c.Control.release():
            break
        time.sleep(0.05)
    controls = _controls(server)
    assert controls[-1] == c.Control.release()
    assert all(a.speed_dps == 0.0 for a in controls[-2].axes)


def test_cli_jog_without_port_is_a_clear_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["gimbal", "jog", "--port", str(tmp_path / "missing"), "--seconds", "0.1"]) == 1
    assert "cannot open" in capsys.readouterr().err


async def test_home_in_angle_mode_and_motor_switching(server: PtyServer) -> None:
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(**LENIENT))
    await gimbal.open()
    try:
        await hold(gimbal, SpeedCommand(yaw_dps=40.0, pitch_dps=20.0), 0.5)
        assert _yaw(server) > 10.0
        assert await gimbal.home((0.0, 0.0, 0.0), speed_dps=60.0, timeout_s=5.0)
        with server.lock:
            assert server.emulator.joint_angles == pytest.approx((0.0, 0.0, 0.0), abs=1.0)
        assert any(cmd.yaw.mode == c.Mode.ANGLE for cmd in _controls(server))
        angles = await gimbal.angles()
        assert angles.imu_angles == pytest.approx((0.0, 0.0, 0.0), abs=1.0)
        await gimbal.motors(False)
        assert not server.emulator.motors_on
        await gimbal.motors(True)
        assert server.emulator.motors_on
    finally:
        await gimbal.close()


def test_cli_jog_ctrl_c_stops_then_releases(server: PtyServer) -> None:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "lookout",
            "gimbal",
            "jog",
            "--port",
            server.path,
            "--yaw",
            "30",
            "--seconds",
            "30",
        ],
        env=dict(os.environ, PYTHONPATH=str(REPO), LOOKOUT_GIMBAL__WATCHDOG_MS="400"),
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(300):  # wait (at most 30 s) until it turns
            if _yaw(server) >= 3.0 or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert _yaw(server) >= 3.0, "jog never moved the gimbal"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    for _ in range(50):  # the emulator may not have read the last frames yet
        if _controls(server)[-1] == c.Control.release():
            break
        time.sleep(0.05)
    *_, zero, release = _controls(server)
    assert all(a.speed_dps == 0.0 for a in zero.axes)
    assert release == c.Control.release()


async def test_control_process_death_stops_and_releases(server: PtyServer) -> None:
    gimbal = SimpleBGCGimbal(server.path, DriverConfig(**LENIENT))
    events = gimbal.events()
    await gimbal.open()
    try:
        await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.3)
        assert gimbal.control.process is not None
        os.kill(gimbal.control.process.pid, signal.SIGKILL)
        fatal = await next_event(events, "fatal", 5.0)
        assert fatal.fatal
        assert await eventually(lambda: _controls(server)[-1] == c.Control.release(), 2.0)
        zero = _controls(server)[-2]
        assert all(a.speed_dps == 0.0 for a in zero.axes)
    finally:
        await gimbal.close()
