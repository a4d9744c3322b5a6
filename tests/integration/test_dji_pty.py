"""The DJI R SDK driver through python-can's own slcan interface on a real pty, against the DJI emulator."""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.errors import GimbalTimeoutError
from lookout.gimbal.commands import Mode
from lookout.gimbal.dji import codec as d
from lookout.gimbal.dji.driver import DjiGimbal
from lookout.gimbal.dji.emulator import DjiEmulator
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.interface import GimbalEvent, SpeedCommand
from lookout.gimbal.pty_server import PtyServer
from tests.integration.gimbal_support import eventually, hold, next_event, noise_injector

REPO = Path(__file__).resolve().parents[2]
LENIENT = {"control_hz": 50.0, "watchdog_s": 0.4}  # a loaded machine's event loop needs slack


@pytest.fixture
def server() -> Iterator[PtyServer[DjiEmulator]]:
    """An emulated DJI RS behind an emulated slcan adapter, served in real time on a pty."""
    with PtyServer(DjiEmulator(EmulatorConfig(tau_s=0.03, latency_s=0.005))) as srv:
        yield srv


def _yaw(server: PtyServer[DjiEmulator]) -> float:
    with server.lock:
        return server.emulator.joint_angles[2]


def _speeds(server: PtyServer[DjiEmulator]) -> list[tuple[float, d.SpeedControl]]:
    with server.lock:
        return list(server.emulator.speeds)


def _driven_yaw_s(speeds: list[tuple[float, d.SpeedControl]]) -> float:
    """How long, on the emulator's clock, the gimbal was told a nonzero yaw speed."""
    start = next(t for t, s in speeds if s.yaw_dps and s.take_over)
    stop = next(t for t, s in speeds if t > start and not (s.yaw_dps and s.take_over))
    return stop - start


async def test_jog_10_dps_for_1_s_moves_about_10_deg(server: PtyServer[DjiEmulator]) -> None:
    gimbal = DjiGimbal("slcan:" + server.path, DriverConfig(**LENIENT))
    await gimbal.open()
    try:
        start = _yaw(server)
        await hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0)
        gimbal.set_speed(SpeedCommand())
        assert await eventually(lambda: server.emulator.model.joint_speeds[2] == pytest.approx(0, abs=0.01))
        moved = _yaw(server) - start
        driven = _driven_yaw_s(_speeds(server))
        latest = gimbal.latest()
    finally:
        await gimbal.close()
    assert driven >= 0.8  # the host held 1 s (emulator clock, give or take a stalled thread)
    # 10 deg/s for 1 s, plus what a 0.4 s watchdog lets through and a stalled thread shifts: generous bounds.
    assert 8.0 < moved < 15.0
    assert latest is not None
    assert latest.joint_angles[2] == pytest.approx(moved, abs=0.5)  # telemetry from the joint-angle replies


async def test_axis_signs_flip_both_command_and_telemetry(server: PtyServer[DjiEmulator]) -> None:
    gimbal = DjiGimbal("slcan:" + server.path, DriverConfig(signs=(1.0, 1.0, -1.0), **LENIENT))
    await gimbal.open()
    try:
        await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.5)
        await asyncio.sleep(0.3)
        latest = gimbal.latest()
    finally:
        await gimbal.close()
    assert _yaw(server) < -4.0  # the gimbal turned the other way
    assert latest is not None
    assert latest.joint_angles[2] > 4.0  # and LookOut sees the way it asked


async def test_watchdog_zeroes_speed_when_requests_stop(server: PtyServer[DjiEmulator]) -> None:
    gimbal = DjiGimbal("slcan:" + server.path, DriverConfig(control_hz=50.0, watchdog_s=0.1))
    events = gimbal.events()
    await gimbal.open()
    try:
        gimbal.set_speed(SpeedCommand(yaw_dps=30.0))  # one request, then silence
        seen: list[GimbalEvent] = []

        async def watchdog() -> None:
            async for event in events:
                seen.append(event)
                if event.kind == "watchdog":
                    return

        await asyncio.wait_for(watchdog(), 5.0)
        assert await eventually(lambda: any(s.yaw_dps == 0 and s.take_over for _, s in _speeds(server)[-3:]))
        assert await eventually(lambda: abs(server.emulator.model.joint_speeds[2]) < 0.01)  # coasted out
        stopped_at = _yaw(server)
        await asyncio.sleep(0.3)
        still_taken = server.emulator.taken_over
    finally:
        await gimbal.close()
    speeds = _speeds(server)
    assert any(s.yaw_dps == 30.0 for _, s in speeds)  # it did turn first
    assert _yaw(server) == pytest.approx(stopped_at, abs=0.1)  # then held still
    assert still_taken  # zero speed, still under control: the host stopped it, not the gimbal's timeout
    assert "no fresh speed request for 100 ms" in seen[-1].message


async def test_close_sends_zero_speed_then_release(server: PtyServer[DjiEmulator]) -> None:
    gimbal = DjiGimbal("slcan:" + server.path, DriverConfig(**LENIENT))
    await gimbal.open()
    await hold(gimbal, SpeedCommand(yaw_dps=20.0, pitch_dps=-5.0), 0.3)
    await gimbal.close()
    assert await eventually(lambda: not server.emulator.taken_over)
    last = [s for _, s in _speeds(server)[-2:]]
    assert [(s.yaw_dps, s.roll_dps, s.pitch_dps, s.take_over) for s in last] == [
        (0.0, 0.0, 0.0, True),
        (0.0, 0.0, 0.0, False),
    ]
    with server.lock:
        assert all(a.mode == Mode.NO_CONTROL for a in server.emulator.model.axes)


async def test_noise_on_the_line_does_not_break_the_link(server: PtyServer[DjiEmulator]) -> None:
    gimbal = DjiGimbal("slcan:" + server.path, DriverConfig(**LENIENT))
    await gimbal.open()
    bad = bytearray(d.encode(d.DjiFrame(0x0E, 0x02, b"\x00\x01\x00\x00\x00\x00\x00\x00", 1, d.REPLY_BIT)))
    bad[-1] ^= 0xFF  # CRC-32 wrong
    noise = [
        b"\x00\xff#garbage\r",  # not slcan at all
        b"t22Z8zzzzzzzzzzzzzzzz\r",  # an slcan frame line that does not parse
        b"".join(f"t2228{c.hex()}\r".encode() for c in d.can_chunks(bytes(bad)) if len(c) == 8),
        b"t2228AAAAAAAAAAAAAAAA\r",  # start-of-frame bytes in a valid CAN frame
        b"t1238DEADBEEF00000000\r",  # another node's frame
    ]
    try:
        start = _yaw(server)
        inject = noise_injector(server, noise)
        await hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0, then_stop=True, each=inject)
        await asyncio.sleep(0.6)
        moved = _yaw(server) - start
        latest = gimbal.latest()
    finally:
        await gimbal.close()
    assert gimbal.line_errors + gimbal.parser.stats.errors > 0  # the noise was seen
    assert 6.0 < moved < 15.0
    assert latest is not None
    assert latest.joint_angles[2] == pytest.approx(moved, abs=0.5)


async def test_no_reply_names_the_can_id_and_the_bit_rate() -> None:
    with PtyServer(Emulator()) as srv:  # a SimpleBGC board: nothing answers on CAN
        gimbal = DjiGimbal("slcan:" + srv.path, DriverConfig(**LENIENT))
        with pytest.raises(GimbalTimeoutError, match=r"no reply on CAN id 0x222 within 1 s: .* 1 Mbit/s"):
            await gimbal.open()
        assert not gimbal.connected


def test_unknown_address_form_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gimbal", "info", "--protocol", "dji", "--port", "usb:thing"]) == 1
    assert "expected slcan:/dev/ttyACM0 or socketcan:can0" in capsys.readouterr().err


def test_cli_emulate_dji_then_info_and_jog(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "lookout", "gimbal", "emulate", "--protocol", "dji", "--pty"],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert first.startswith("PTY /dev/"), first
        port = "slcan:" + first.split()[1]
        monkeypatch.setenv("LOOKOUT_GIMBAL__WATCHDOG_MS", "400")
        assert main(["gimbal", "info", "--protocol", "dji", "--port", port]) == 0
        out = capsys.readouterr().out
        assert "DJI R SDK" in out
        assert "joint angles" in out
        monkeypatch.setenv("LOOKOUT_GIMBAL__PROTOCOL", "dji")  # the setting chooses it as well
        assert main(["gimbal", "jog", "--port", port, "--yaw", "20", "--seconds", "0.5"]) == 0
        out = capsys.readouterr().out
        moved = float(out.split("moved yaw ")[1].split()[0])
        assert 6.0 < moved < 20.0
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    time.sleep(0)


async def test_reconnects_after_the_adapter_is_unplugged_and_plugged_back(tmp_path: Path) -> None:
    link = tmp_path / "can0"
    with PtyServer(DjiEmulator(EmulatorConfig(tau_s=0.03)), link=link) as srv:
        gimbal = DjiGimbal(f"slcan:{link}", DriverConfig(**LENIENT))
        events = gimbal.events()
        await gimbal.open()
        try:
            srv.unplug()
            lost = await next_event(events, "disconnected", 5.0)
            assert "reconnecting" in lost.message
            await asyncio.sleep(0.3)
            srv.replug()
            await next_event(events, "reconnected", 10.0)
            start = _yaw(srv)
            await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.8)
            moved = _yaw(srv) - start
        finally:
            await gimbal.close()
        assert moved > 8.0  # driven again after the reconnect
        assert await eventually(lambda: not srv.emulator.taken_over)  # and released at the end
