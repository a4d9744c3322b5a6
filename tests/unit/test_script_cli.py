"""`lookout script check` and `lookout script schema`: output lines and exit codes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from lookout.cli import main
from tests.unit.script_support import cue, frame_step, script_data

ROOT = Path(__file__).resolve().parents[2]


def _write(path: Path, data: object) -> str:
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return str(path)


def test_check_valid_files_prints_ok_and_exits_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first = _write(tmp_path / "a.json", script_data())
    second = str(ROOT / "examples" / "demo-walker.json")
    assert main(["script", "check", first, second]) == 0
    assert capsys.readouterr().out.splitlines() == [f"{first}: ok", f"{second}: ok"]


def test_check_lists_every_error_of_every_file_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = script_data(
        frame_step("ghost", at=(1.5, 0.5), until=cue("speech", phrase="cut to blue")),
        frame_step(until=cue("speech", phrase="cut to glue")),
    )
    invalid = _write(tmp_path / "bad.json", bad)
    good = _write(tmp_path / "good.json", script_data())
    syntax = tmp_path / "syntax.json"
    syntax.write_text('{"name": "x",,}', encoding="utf-8")
    missing = str(tmp_path / "missing.json")
    assert main(["script", "check", invalid, good, str(syntax), missing]) == 2
    lines = capsys.readouterr().out.splitlines()
    assert lines[:3] == [
        f"{invalid}: scripts[0].steps[0].behavior.targets[0].actor: actor 'ghost' is not declared in actors "
        "(declared: 'blue', 'red')",
        f"{invalid}: scripts[0].steps[0].behavior.targets[0].at: point [1.5, 0.5] is outside the frame; "
        "x, y must be in [0, 1]",
        f"{invalid}: scripts[0].steps[1].until.phrase: cue phrase 'cut to glue' sounds too much like "
        "cue phrase 'cut to blue' at scripts[0].steps[0].until.phrase (1 phoneme edit, distance 0.12; "
        "need at least 2 edits and a distance above 0.20)",
    ]
    assert lines[3] == f"{good}: ok"
    syntax_message = (
        "JSON syntax error at line 1, column 14: Expecting property name enclosed in double quotes"
    )
    assert lines[4] == f"{syntax}: $: {syntax_message}"
    assert lines[5] == f"{missing}: $: cannot read file: No such file or directory"
    assert len(lines) == 6


def test_schema_prints_the_json_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["script", "schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "LookOut script file"
    assert "Step" in schema["$defs"]


@pytest.mark.parametrize(
    "argv", [["script", "--help"], ["script", "check", "--help"], ["script", "schema", "--help"]]
)
def test_help_everywhere(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        main(argv)
    assert exited.value.code == 0
    assert "usage: lookout script" in capsys.readouterr().out


def test_check_runs_as_a_module_with_exit_status(tmp_path: Path) -> None:
    invalid = _write(tmp_path / "bad.json", {"lookout_script_version": 1})
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-m", "lookout", "script", "check", invalid],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert done.returncode == 2
    assert done.stdout.splitlines() == [
        f"{invalid}: name: required field is missing",
        f"{invalid}: scripts: required field is missing",
    ]
