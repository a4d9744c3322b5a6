"""The live controller's configuration from the settings: guide-camera intrinsics and the variant."""

from __future__ import annotations

from lookout.control.config import Ablation, CameraIntrinsics, ControllerConfig
from lookout.settings import CameraSettings, ControlSettings, Settings

ABLATIONS: dict[str, Ablation] = {"full": "none", "standard": "standard", "binary-weights": "binary-weights"}


def guide_intrinsics(camera: CameraSettings) -> CameraIntrinsics:
    """The guide camera's intrinsics: the calibrated focal length when there is one, else hfov_deg; the
    vertical field of view follows from each frame's size."""
    if camera.focal_px is not None and camera.focal_width is not None:
        return CameraIntrinsics.from_focal(camera.focal_px, camera.focal_width)
    return CameraIntrinsics(hfov_deg=camera.hfov_deg)


def framing_options(control: ControlSettings) -> dict[str, object]:
    """The ControllerConfig fields behind `control.framing_filter` (the target filter is measured with
    the re-acquisition reach that grows with the time unseen)."""
    if control.framing_filter == "target":
        return {"framing_filter": "target", "reacquire_speed": 0.5}
    return {"framing_filter": "speed"}


def controller_config(settings: Settings) -> ControllerConfig:
    """The controller `lookout run` and LookOut use: the configured variant over the guide camera."""
    return ControllerConfig.model_validate(
        {
            "ablation": ABLATIONS[settings.control.controller],
            "guide": guide_intrinsics(settings.camera),
            **framing_options(settings.control),
        }
    )
