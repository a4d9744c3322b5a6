"""The live controller from the settings: guide-camera intrinsics, the variant, and `run --controller`."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pytest

from lookout.camera.replay import FakeCamera
from lookout.cli import main
from lookout.cli.run import register, run_settings
from lookout.control.config import CameraIntrinsics
from lookout.control.controller import Controller
from lookout.control.from_settings import controller_config, guide_intrinsics
from lookout.control.request import ControlRequest, FramingTarget
from lookout.errors import ConfigError
from lookout.gimbal.fake import FakeGimbal
from lookout.observations import ActorObservation, FrameObservation
from lookout.runtime.clock import FakeClock
from lookout.runtime.daemon import LookOut
from lookout.script.loader import parse_script
from lookout.settings import CameraSettings, Settings, load_settings

SCRIPT = {
    "lookout_script_version": 1,
    "name": "one",
    "actors": [{"id": "a"}],
    "scripts": [{"id": "main", "steps": [{"behavior": {"type": "hold"}}]}],
}


def test_the_default_guide_camera_is_the_papers_90_degrees_with_the_frames_aspect() -> None:
    guide = guide_intrinsics(CameraSettings())
    assert guide.hfov_deg == 90.0
    tx, ty = guide.half_tangents(1.0, (1280, 720))
    assert tx == pytest.approx(1.0)
    assert ty == pytest.approx(720 / 1280)  # vertical from the frame: 58.7 deg, not 90 or 34
    assert guide.half_tangents(1.0, (640, 480))[1] == pytest.approx(0.75)


def test_a_calibrated_focal_length_sets_the_field_of_view() -> None:
    guide = guide_intrinsics(CameraSettings(focal_px=640.0, focal_width=1280))
    assert guide.hfov_deg == pytest.approx(90.0)
    narrow = CameraIntrinsics.from_focal(1000.0, 1280)
    assert narrow.hfov_deg == pytest.approx(math.degrees(2 * math.atan(0.64)))
    with pytest.raises(ValueError, match="focal_width"):
        CameraSettings(focal_px=640.0)


def test_the_field_of_view_scales_the_angle_error() -> None:
    """The same screen error asks for a bigger turn from a wider camera."""
    request = ControlRequest("frame", (FramingTarget("a", (0.5, 0.5)),))
    box = (0.7 * 640 - 10, 0.5 * 360 - 16, 20.0, 80.0)
    observation = FrameObservation(0.0, (640, 360), {"a": ActorObservation("a", box)})
    errors = []
    for hfov in (60.0, 90.0):
        settings = Settings(camera=CameraSettings(hfov_deg=hfov))
        out = Controller(controller_config(settings)).update(0.0, request, observation)
        errors.append(out.debug.error_deg[0])
    assert errors[0] == pytest.approx(math.degrees(math.atan(0.4 * math.tan(math.radians(30)))), rel=1e-3)
    assert errors[1] == pytest.approx(math.degrees(math.atan(0.4)), rel=1e-3)


@pytest.mark.parametrize(("name", "ablation"), [("full", "none"), ("standard", "standard")])
def test_the_controller_setting_picks_the_variant(name: str, ablation: str, tmp_path: Path) -> None:
    toml = tmp_path / "lookout.toml"
    toml.write_text(f'[control]\ncontroller = "{name}"\n')
    assert controller_config(load_settings(toml)).ablation == ablation


@pytest.mark.parametrize(("name", "reach"), [("speed", 0.0), ("target", 0.5)])
def test_the_framing_filter_setting_picks_where_the_smoothing_sits(
    name: str, reach: float, tmp_path: Path
) -> None:
    toml = tmp_path / "lookout.toml"
    toml.write_text(f'[control]\nframing_filter = "{name}"\n')
    config = controller_config(load_settings(toml))
    assert (config.framing_filter, config.reacquire_speed) == (name, reach)


def test_run_rejects_an_unknown_controller(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["run", "--script", "x.json", "--emulate", "--controller", "lazy"])
    assert "--controller" in capsys.readouterr().err


def test_a_bad_controller_setting_names_the_field(tmp_path: Path) -> None:
    toml = tmp_path / "lookout.toml"
    toml.write_text('[control]\ncontroller = "lazy"\n')
    with pytest.raises(ConfigError, match=r"control\.controller"):
        load_settings(toml)


def test_run_controller_flag_reaches_the_live_controller(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    toml = tmp_path / "lookout.toml"
    toml.write_text('[control]\ncontroller = "standard"\n[camera]\nhfov_deg = 70.0\n')
    for flag, expected in ((["--controller", "binary-weights"], "binary-weights"), ([], "standard")):
        args = parser.parse_args(["run", "--script", "s.json", "--emulate", *flag])
        args.config = str(toml)
        settings = run_settings(args)
        lo = LookOut(settings, parse_script(SCRIPT), FakeCamera([], FakeClock()), FakeGimbal())
        assert lo.controller.config.ablation == expected
        assert lo.controller.config.guide.hfov_deg == 70.0
