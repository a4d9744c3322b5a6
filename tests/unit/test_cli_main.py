"""The command line's start: `lookout --help` imports no command's dependencies, each command's help
text is read from its module unimported, and -v works before or after the command."""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys

from lookout.cli import build_parser, command_help, command_modules
from lookout.settings import REPO_ROOT

HEAVY = ("numpy", "cv2", "onnxruntime", "onnx", "scipy", "aiohttp", "matplotlib", "rich", "pydantic")


def test_help_loads_no_heavy_module() -> None:
    code = (
        "import sys\n"
        "from lookout.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        f"print('loaded:', ','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert "replay" in done.stdout  # every command listed
    assert done.stdout.strip().splitlines()[-1] == "loaded:"  # none of the heavy modules was imported


def test_each_module_registers_its_own_name_with_the_help_read_unimported() -> None:
    for name in command_modules():
        parser = argparse.ArgumentParser()
        subparsers = parser.add_subparsers()
        importlib.import_module(f"lookout.cli.{name}").register(subparsers)
        assert list(subparsers.choices) == [name]
        shown = {a.dest: a.help for a in subparsers._choices_actions}
        assert shown[name] == command_help(name), name


def test_verbose_before_or_after_the_command() -> None:
    parser = build_parser(only="config")
    assert parser.parse_args(["-v", "config", "show"]).verbose
    assert parser.parse_args(["config", "-v", "show"]).verbose
    assert parser.parse_args(["config", "show", "-v"]).verbose
    assert not parser.parse_args(["config", "show"]).verbose
    assert build_parser(only="run").parse_args(["run", "--script", "x", "--emulate", "-v"]).verbose
