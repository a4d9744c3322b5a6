"""`lookout run --protocol dji --emulate`: a script end to end on the DJI emulator, over slcan on a pty."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import lookout.cli.run
from lookout.cli import main
from lookout.gimbal.dji.emulator import DjiEmulator
from tests.integration.test_daemon_live import RIGHT_OF_THE_WALKER

pytestmark = [pytest.mark.data, pytest.mark.slow]


def test_lookout_run_with_the_dji_emulator(
    tracking_root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    made: list[DjiEmulator] = []

    class Recorded(DjiEmulator):
        def __init__(self) -> None:
            super().__init__()
            made.append(self)

    monkeypatch.setattr(lookout.cli.run, "DjiEmulator", Recorded)
    script = tmp_path / "script.json"
    script.write_text(json.dumps(RIGHT_OF_THE_WALKER))
    code = main([
        "run", "--script", str(script), "--frames", str(tracking_root / "otb" / "Skating1" / "img"),
        "--fps", "20", "--protocol", "dji", "--emulate", "--enroll", "walker=368.6,192.1,26,62.5",
        "--automatic", "--no-speech", "--duration", "8",
    ])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "safe stop" not in out
    assert "enrolled walker" in out
    assert "automatic" in out.lower()
    (emulator,) = made
    speeds = [s for _, s in emulator.speeds]
    # The loop drove the gimbal's speed control all along (how far the script turned it depends on the
    # tracker keeping up, which a loaded machine does not promise: not asserted here).
    assert sum(s.take_over for s in speeds) > 50
    assert [(s.yaw_dps, s.roll_dps, s.pitch_dps, s.take_over) for s in speeds[-2:]] == [
        (0.0, 0.0, 0.0, True),
        (0.0, 0.0, 0.0, False),
    ]  # and the exit stopped it, then released it
