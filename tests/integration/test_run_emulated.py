"""`lookout run --protocol dji|mavlink --emulate`: a script end to end on that protocol's emulator, over its
real transport (slcan on a pty; UDP on loopback)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

import lookout.gimbal.protocols
from lookout.cli import main
from lookout.gimbal.dji.emulator import DjiEmulator
from lookout.gimbal.mavlink import codec as m
from lookout.gimbal.mavlink.emulator import MavlinkEmulator
from tests.integration.test_daemon_live import RIGHT_OF_THE_WALKER

pytestmark = [pytest.mark.data, pytest.mark.slow]


def _run(protocol: str, emulator: str, tracking_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
         capsys: pytest.CaptureFixture[str]) -> Any:  # fmt: skip
    """Run the walker script for 8 s on `protocol`'s emulator; the emulator it ran on."""
    made: list[Any] = []
    base = getattr(lookout.gimbal.protocols, emulator)

    class Recorded(base):  # type: ignore[misc, valid-type]
        def __init__(self, *args: Any) -> None:
            super().__init__(*args)
            made.append(self)

    monkeypatch.setattr(lookout.gimbal.protocols, emulator, Recorded)
    script = tmp_path / "script.json"
    script.write_text(json.dumps(RIGHT_OF_THE_WALKER))
    code = main([
        "run", "--script", str(script), "--frames", str(tracking_root / "otb" / "Skating1" / "img"),
        "--fps", "20", "--protocol", protocol, "--emulate", "--enroll", "walker=368.6,192.1,26,62.5",
        "--automatic", "--no-speech", "--duration", "8",
    ])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "safe stop" not in out
    assert "enrolled walker" in out
    assert "automatic" in out.lower()
    (made_one,) = made
    return made_one


def test_lookout_run_with_the_dji_emulator(
    tracking_root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    emulator: DjiEmulator = _run("dji", "DjiEmulator", tracking_root, tmp_path, monkeypatch, capsys)
    speeds = [s for _, s in emulator.speeds]
    # The loop drove the gimbal's speed control all along (how far the script turned it depends on the
    # tracker keeping up, which a loaded machine does not promise: not asserted here).
    assert sum(s.take_over for s in speeds) > 50
    assert [(s.yaw_dps, s.roll_dps, s.pitch_dps, s.take_over) for s in speeds[-2:]] == [
        (0.0, 0.0, 0.0, True),
        (0.0, 0.0, 0.0, False),
    ]  # and the exit stopped it, then released it


def test_lookout_run_with_the_mavlink_emulator(
    tracking_root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    emulator: MavlinkEmulator = _run(
        "mavlink", "MavlinkEmulator", tracking_root, tmp_path, monkeypatch, capsys
    )
    assert len(emulator.rates) > 50  # rate setpoints all along, taken from the component in control
    sent = [msg for _, msg in emulator.received if msg.get_type() != "HEARTBEAT"][-2:]
    assert sent[0].get_type() == "GIMBAL_MANAGER_SET_PITCHYAW"
    assert (sent[0].pitch_rate, sent[0].yaw_rate) == (0.0, 0.0)  # the exit stopped it
    assert math.isnan(sent[0].yaw)
    assert (sent[1].command, sent[1].param1) == (m.CONFIGURE, m.RELEASE_CONTROL)  # then released it
    assert emulator.controller is None
