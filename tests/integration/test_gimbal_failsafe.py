"""The fail-safe over a pty: every process fault stops the emulated gimbal within 300 ms, on its own clock.

Each case drives yaw at 30 deg/s from a real host subprocess (`python -m lookout.gimbal.faults`),
injects one fault with a signal and reads from the emulator when the board last drove an axis.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.faults import FaultResult, measure
from lookout.gimbal.pty_server import PtyServer

LIMIT_S = 0.3


@pytest.fixture
def server() -> Iterator[PtyServer]:
    """An emulated board served in real time on a pty from a thread of this process."""
    with PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.005))) as srv:
        yield srv


def _stopped_in_time(result: FaultResult) -> None:
    assert result.driven_s <= LIMIT_S, f"the board drove the gimbal {result.driven_s * 1000:.0f} ms on"


def test_host_kill_9_the_control_process_stops_and_releases(server: PtyServer) -> None:
    result = measure(server, "process", "host_kill")
    _stopped_in_time(result)
    assert result.released  # the control process saw its parent go: zero speed, then NO_CONTROL


def test_host_sigstop_the_control_process_stops_releases_and_reports(server: PtyServer) -> None:
    result = measure(server, "process", "host_stop")
    _stopped_in_time(result)
    assert result.released  # no host heartbeat: zero speed, then NO_CONTROL
    assert "host_stalled" in result.kinds(), result.events  # said once the host runs again


def test_control_process_kill_9_the_host_stops_releases_and_reports(server: PtyServer) -> None:
    result = measure(server, "process", "control_kill")
    _stopped_in_time(result)
    assert result.released
    assert result.kinds().count("fatal") == 1, result.events


def test_control_process_sigstop_the_host_stops_releases_and_reports(server: PtyServer) -> None:
    result = measure(server, "process", "control_stop")
    _stopped_in_time(result)
    assert result.released  # the board's timeout alone would not release: the host did
    fatal = [e for e in result.events if e["kind"] == "fatal"]
    assert len(fatal) == 1, result.events
    assert "stalled" in fatal[0]["message"]


@pytest.mark.parametrize("fault", ["both_kill", "both_stop"])
def test_host_and_control_process_both_gone_the_board_stops_itself(server: PtyServer, fault: str) -> None:
    result = measure(server, "process", fault)
    _stopped_in_time(result)
    assert result.board_trips >= 1  # nobody else is left: the board's own CONTROL timeout


def test_thread_loop_host_kill_9_the_board_stops_itself(server: PtyServer) -> None:
    result = measure(server, "thread", "host_kill")
    _stopped_in_time(result)
    assert result.board_trips >= 1


def test_thread_loop_host_sigstop_the_board_stops_it_and_the_host_reports(server: PtyServer) -> None:
    result = measure(server, "thread", "host_stop")
    _stopped_in_time(result)
    assert result.board_trips >= 1
    assert "host_stalled" in result.kinds(), result.events
