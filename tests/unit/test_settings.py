"""Settings precedence and errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from lookout.errors import ConfigError
from lookout.settings import load_settings


def test_flags_beat_environment_beat_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = tmp_path / "lookout.toml"
    cfg.write_text('log_level = "WARNING"\n[gimbal]\nbaud = 57600\ncontrol_hz = 50\n')
    monkeypatch.setenv("LOOKOUT_GIMBAL__CONTROL_HZ", "60")
    s = load_settings(cfg, log_level="DEBUG")
    assert s.log_level == "DEBUG"
    assert s.gimbal.control_hz == 60
    assert s.gimbal.baud == 57600


def test_bad_value_names_the_field(tmp_path: Path) -> None:
    cfg = tmp_path / "lookout.toml"
    cfg.write_text("[gimbal]\nbaud = -3\n")
    with pytest.raises(ConfigError, match=r"gimbal\.baud"):
        load_settings(cfg)


def test_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such settings file"):
        load_settings(tmp_path / "nope.toml")


def test_data_root_from_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("LOOKOUT_DATA", str(tmp_path))
    assert load_settings().data == tmp_path
