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


@pytest.mark.parametrize("value", ["0", "-1"])
def test_the_board_timeout_cannot_be_switched_off(monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv("LOOKOUT_GIMBAL__BOARD_TIMEOUT_MS", value)
    with pytest.raises(
        ConfigError, match=r"gimbal\.board_timeout_ms: .*cannot be switched off.*last fail-safe"
    ):
        load_settings()


@pytest.mark.parametrize(
    ("timeout", "hz", "why"),
    [
        ("251", "80", "at most 250 ms"),
        ("40", "80", "at least 50 ms"),
        ("100", "20", "under 3 control periods"),
    ],
)
def test_the_board_timeout_has_a_floor_and_a_ceiling(
    monkeypatch: pytest.MonkeyPatch, timeout: str, hz: str, why: str
) -> None:
    monkeypatch.setenv("LOOKOUT_GIMBAL__BOARD_TIMEOUT_MS", timeout)
    monkeypatch.setenv("LOOKOUT_GIMBAL__CONTROL_HZ", hz)
    with pytest.raises(ConfigError, match=rf"gimbal\.board_timeout_ms: .*{why}"):
        load_settings()


def test_the_board_timeout_default_and_its_bounds_are_accepted(monkeypatch: pytest.MonkeyPatch) -> None:
    assert load_settings().gimbal.board_timeout_ms == 250
    for value in ("50", "250"):
        monkeypatch.setenv("LOOKOUT_GIMBAL__BOARD_TIMEOUT_MS", value)
        assert load_settings().gimbal.board_timeout_ms == int(value)


def test_v1_frames_are_refused_unless_the_setting_allows_them(monkeypatch: pytest.MonkeyPatch) -> None:
    from lookout.gimbal.driver_config import driver_config

    assert driver_config(load_settings().gimbal).accept_v1 is False
    monkeypatch.setenv("LOOKOUT_GIMBAL__ACCEPT_V1", "true")
    assert driver_config(load_settings().gimbal).accept_v1 is True
