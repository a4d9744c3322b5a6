"""The MAVLink gimbal v2 driver over real UDP on loopback (and a pty), against the MAVLink emulator."""

from __future__ import annotations

import asyncio
import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.errors import GimbalTimeoutError
from lookout.gimbal.commands import Mode
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import EmulatorConfig
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.mavlink import codec as m
from lookout.gimbal.mavlink.driver import MavlinkGimbal
from lookout.gimbal.mavlink.emulator import MavlinkEmulator, RateSetpoint
from lookout.gimbal.mavlink.udp_server import UdpServer, free_udp_port
from lookout.gimbal.pty_server import PtyServer
from tests.integration.gimbal_support import eventually, hold, next_event, noise_injector

REPO = Path(__file__).resolve().parents[2]
LENIENT = {"control_hz": 50.0, "watchdog_s": 0.4}  # a loaded machine's event loop needs slack
EMULATED = EmulatorConfig(tau_s=0.03, latency_s=0.005)


@pytest.fixture
def server() -> Iterator[UdpServer]:
    """An emulated MAVLink gimbal streaming to a free loopback port in real time."""
    with UdpServer(MavlinkEmulator(EMULATED), free_udp_port()) as srv:
        yield srv


def _yaw(server: UdpServer | PtyServer[MavlinkEmulator]) -> float:
    with server.lock:
        return server.emulator.joint_angles[2]


def _rates(server: UdpServer) -> list[RateSetpoint]:
    with server.lock:
        return list(server.emulator.rates)


def _driven_yaw_s(rates: list[RateSetpoint]) -> float:
    """How long, on the emulator's clock, the gimbal was told a nonzero yaw rate."""
    start = next(r.t for r in rates if r.yaw_dps)
    return next(r.t for r in rates if r.t > start and not r.yaw_dps) - start


async def test_jog_10_dps_for_1_s_moves_about_10_deg(server: UdpServer) -> None:
    gimbal = MavlinkGimbal(server.address, DriverConfig(**LENIENT))
    await gimbal.open()
    try:
        start = _yaw(server)
        await hold(gimbal, SpeedCommand(yaw_dps=10.0), 1.0, then_stop=True)
        assert await eventually(lambda: server.emulator.model.joint_speeds[2] == pytest.approx(0, abs=0.01))
        await asyncio.sleep(0.1)  # one more attitude status after the stop
        moved = _yaw(server) - start
        driven = _driven_yaw_s(_rates(server))
        latest = gimbal.latest()
        hz = 1.0 / server.emulator.status_period_s
    finally:
        await gimbal.close()
    assert driven >= 0.8  # the host held 1 s (emulator clock, give or take a stalled thread)
    assert 8.0 < moved < 13.0
    assert hz == pytest.approx(50.0)  # SET_MESSAGE_INTERVAL asked for telemetry_hz
    assert latest is not None
    assert latest.joint_angles[2] == pytest.approx(moved, abs=0.5)  # from GIMBAL_DEVICE_ATTITUDE_STATUS
    assert server.emulator.stats.host_heartbeats >= 1


async def test_pitch_down_is_mavlink_pitch_up_negative_and_signs_flip_both_ways(server: UdpServer) -> None:
    gimbal = MavlinkGimbal(server.address, DriverConfig(signs=(1.0, 1.0, -1.0), **LENIENT))
    await gimbal.open()
    try:
        await hold(gimbal, SpeedCommand(yaw_dps=20.0, pitch_dps=10.0), 0.5)
        await asyncio.sleep(0.3)
        latest = gimbal.latest()
        wire = [msg for _, msg in server.emulator.received if msg.get_type() == "GIMBAL_MANAGER_SET_PITCHYAW"]
    finally:
        await gimbal.close()
    assert any(msg.pitch_rate < 0 and msg.yaw_rate < 0 for msg in wire)  # down = negative; yaw sign -1
    with server.lock:
        _roll, pitch, yaw = server.emulator.joint_angles
    assert yaw < -4.0
    assert pitch > 2.0
    assert latest is not None
    assert latest.joint_angles[2] > 4.0
    assert latest.joint_angles[1] > 2.0


async def test_watchdog_zeroes_speed_when_requests_stop(server: UdpServer) -> None:
    gimbal = MavlinkGimbal(server.address, DriverConfig(control_hz=50.0, watchdog_s=0.1))
    events = gimbal.events()
    await gimbal.open()
    try:
        gimbal.set_speed(SpeedCommand(yaw_dps=30.0))  # one request, then silence
        event = await next_event(events, "watchdog", 5.0)
        assert await eventually(lambda: all(r.yaw_dps == 0 for r in _rates(server)[-3:]))
        assert await eventually(lambda: abs(server.emulator.model.joint_speeds[2]) < 0.01)  # coasted out
        stopped_at = _yaw(server)
        await asyncio.sleep(0.3)
        controller = server.emulator.controller
    finally:
        await gimbal.close()
    assert any(r.yaw_dps == pytest.approx(30.0) for r in _rates(server))  # it did turn first
    assert _yaw(server) == pytest.approx(stopped_at, abs=0.1)  # then held still
    assert controller == (m.OWN_SYSTEM, m.OWN_COMPONENT)  # still in control: the host stopped it
    assert "no fresh speed request for 100 ms" in event.message


async def test_close_sends_zero_rate_then_release(server: UdpServer) -> None:
    gimbal = MavlinkGimbal(server.address, DriverConfig(**LENIENT))
    await gimbal.open()
    await hold(gimbal, SpeedCommand(yaw_dps=20.0, pitch_dps=-5.0), 0.3)
    await gimbal.close()
    assert await eventually(lambda: server.emulator.controller is None)
    with server.lock:
        sent = [msg for _, msg in server.emulator.received if msg.get_type() != "HEARTBEAT"][-2:]
        axes = list(server.emulator.model.axes)
    assert sent[0].get_type() == "GIMBAL_MANAGER_SET_PITCHYAW"
    assert (sent[0].pitch_rate, sent[0].yaw_rate) == (0.0, 0.0)
    assert math.isnan(sent[0].pitch)  # rates only
    assert math.isnan(sent[0].yaw)
    assert sent[1].get_type() == "COMMAND_LONG"
    assert sent[1].command == m.CONFIGURE
    assert (sent[1].param1, sent[1].param2) == (m.RELEASE_CONTROL, m.RELEASE_CONTROL)
    assert all(a.mode == Mode.NO_CONTROL for a in axes)


async def test_noise_on_the_network_does_not_break_the_link(server: UdpServer) -> None:
    gimbal = MavlinkGimbal(server.address, DriverConfig(**LENIENT))
    await gimbal.open()
    bad = bytearray(m.attitude_status(m.MavCodec(component=154), 0.0, (0.0, 0.0, 90.0), 90.0))
    bad[-2] ^= 0xFF  # CRC wrong: must not be read as yaw 90
    noise = [
        b"\x00\xff garbage",
        b"\xfd\xff" + bytes(30),  # a MAVLink 2 header announcing more than arrives
        bytes(bad),
        b"\xfe\x09" + bytes(15),  # MAVLink 1 start byte
        m.MavCodec(system=7, component=1).heartbeat(),  # another system's heartbeat: valid, not ours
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
    assert gimbal.codec.bad_data > 0  # the noise was seen
    assert (7, 1, 18) in gimbal.heard
    assert gimbal.device == (1, 154)
    assert 6.0 < moved < 15.0
    assert latest is not None
    assert latest.joint_angles[2] == pytest.approx(moved, abs=0.5)


async def test_no_attitude_status_names_the_message_and_the_address() -> None:
    port = free_udp_port()
    gimbal = MavlinkGimbal(f"udp:127.0.0.1:{port}", DriverConfig(**LENIENT))
    with pytest.raises(
        GimbalTimeoutError, match=rf"udp:127.0.0.1:{port}: no GIMBAL_DEVICE_ATTITUDE_STATUS within 1 s"
    ):
        await gimbal.open()
    assert not gimbal.connected


async def test_reconnects_after_the_emulator_is_killed_and_restarted() -> None:
    port = free_udp_port()
    first = UdpServer(MavlinkEmulator(EMULATED), port)
    gimbal = MavlinkGimbal(first.start(), DriverConfig(**LENIENT), link_timeout_s=0.5)
    events = gimbal.events()
    await gimbal.open()
    second = UdpServer(MavlinkEmulator(EMULATED), port)
    try:
        first.stop()  # the gimbal goes silent
        lost = await next_event(events, "disconnected", 5.0)
        assert "nothing from gimbal 1/154" in lost.message
        second.start()  # a new process: a new source port, a fresh gimbal not in anyone's control
        await next_event(events, "reconnected", 10.0)
        assert await eventually(lambda: second.emulator.controller is not None)
        start = _yaw(second)
        await hold(gimbal, SpeedCommand(yaw_dps=20.0), 0.8)
        await asyncio.sleep(0.2)
        moved = _yaw(second) - start
    finally:
        await gimbal.close()
        await eventually(lambda: second.emulator.controller is None)
        second.stop()
    assert moved > 8.0  # driven again after the restart
    assert second.emulator.controller is None  # and released at the end


async def test_serial_link_on_a_pty() -> None:
    with PtyServer(MavlinkEmulator(EMULATED)) as srv:
        gimbal = MavlinkGimbal(f"serial:{srv.path}", DriverConfig(**LENIENT))
        await gimbal.open()
        try:
            start = _yaw(srv)
            await hold(gimbal, SpeedCommand(yaw_dps=10.0), 0.6)
            await asyncio.sleep(0.3)
            moved = _yaw(srv) - start
        finally:
            await gimbal.close()
        assert 4.0 < moved < 10.0
        assert await eventually(lambda: srv.emulator.controller is None)


def test_cli_emulate_mavlink_then_info_and_jog(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    port = free_udp_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "lookout", "gimbal", "emulate", "--protocol", "mavlink", "--udp", str(port)],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline().split()
        assert first == ["UDP", f"udp:127.0.0.1:{port}"]
        monkeypatch.setenv("LOOKOUT_GIMBAL__WATCHDOG_MS", "400")
        assert main(["gimbal", "info", "--protocol", "mavlink", "--port", first[1]]) == 0
        out = capsys.readouterr().out
        assert "MAVLink gimbal v2" in out
        assert "device (1, 154)" in out
        monkeypatch.setenv("LOOKOUT_GIMBAL__PROTOCOL", "mavlink")  # the setting chooses it as well
        assert main(["gimbal", "jog", "--port", first[1], "--yaw", "20", "--seconds", "0.5"]) == 0
        moved = float(capsys.readouterr().out.split("moved yaw ")[1].split()[0])
        assert 6.0 < moved < 20.0
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_unknown_address_form_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gimbal", "info", "--protocol", "mavlink", "--port", "tcp:1.2.3.4:5760"]) == 1
    assert "expected udp:HOST:PORT (listen)" in capsys.readouterr().err
