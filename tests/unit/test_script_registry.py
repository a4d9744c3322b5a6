"""Behavior and cue kinds are discovered from their package: a new kind is a new module."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from behaviors.base import Behavior
from lookout.errors import ConfigError
from lookout.script.registry import discover

SPIN = """
from typing import Literal
from behaviors.base import Behavior

class SpinBehavior(Behavior):
    type: Literal["spin"] = "spin"

BEHAVIOR = SpinBehavior
"""


@pytest.fixture
def kinds_package(tmp_path: Path) -> Iterator[Path]:
    """An importable package `extra_kinds` in a temporary folder."""
    package = tmp_path / "extra_kinds"
    package.mkdir()
    (package / "__init__.py").write_text("")
    sys.path.insert(0, str(tmp_path))
    yield package
    sys.path.remove(str(tmp_path))
    for name in [name for name in sys.modules if name.startswith("extra_kinds")]:
        del sys.modules[name]


def test_a_module_with_a_model_adds_a_kind(kinds_package: Path) -> None:
    (kinds_package / "spin.py").write_text(SPIN)
    (kinds_package / "_helpers.py").write_text("X = 1\n")  # private modules are skipped
    found = discover("extra_kinds", [str(kinds_package)], "BEHAVIOR", Behavior)
    assert list(found) == ["spin"]
    assert found["spin"]().request(0.0).kind == "hold"


def test_a_module_without_its_model_is_an_error(kinds_package: Path) -> None:
    (kinds_package / "broken.py").write_text("VALUE = 1\n")
    with pytest.raises(ConfigError, match=r"extra_kinds\.broken has no BEHAVIOR"):
        discover("extra_kinds", [str(kinds_package)], "BEHAVIOR", Behavior)


def test_two_modules_with_one_tag_are_an_error(kinds_package: Path) -> None:
    (kinds_package / "spin.py").write_text(SPIN)
    (kinds_package / "spin_again.py").write_text(SPIN)
    with pytest.raises(ConfigError, match="unique `type`"):
        discover("extra_kinds", [str(kinds_package)], "BEHAVIOR", Behavior)
