"""LookOut.reload_script: a malformed file is refused and said, the running script untouched; a good one
runs from its start in manual mode."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from lookout.errors import ScriptError
from lookout.runtime.clock import FakeClock
from tests.unit.test_daemon_loop import SCRIPT, _lookout, run_for


@pytest.mark.parametrize(
    "text",
    [
        '{"lookout_script_version": 1, "name": ',
        json.dumps({**SCRIPT, "actors": [{"id": "person", "kind": 7}]}),
    ],
    ids=["truncated", "wrong-type"],
)
async def test_a_malformed_reload_is_refused_and_the_script_runs_on(text: str, tmp_path: Path) -> None:
    clock = FakeClock()
    lo, _, speaker, _ = _lookout(clock)
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    async with lo:
        lo.command("automatic")
        await run_for(clock, 0.2)
        with pytest.raises(ScriptError, match=r"bad\.json"):
            lo.reload_script(bad)
        await run_for(clock, 0.2)
        assert lo.script.name == "unit"
        assert lo.state.mode == "automatic"
    assert any("script not reloaded, unit runs on" in s and "bad.json" in s for s in speaker.said), (
        speaker.said
    )


async def test_a_good_reload_runs_the_new_script_in_manual_mode(tmp_path: Path) -> None:
    clock = FakeClock()
    lo, gimbal, speaker, _ = _lookout(clock)
    other = copy.deepcopy(SCRIPT)
    other["name"] = "other"
    path = tmp_path / "other.json"
    path.write_text(json.dumps(other))
    async with lo:
        lo.command("automatic")
        await run_for(clock, 0.2)
        lo.reload_script(path)
        await run_for(clock, 0.2)
        assert lo.script.name == "other"
        assert lo.state.mode == "manual"
        assert lo.state.step == 0
        assert gimbal.released
    assert any("script other loaded; manual mode" in s for s in speaker.said)
