"""A virtual guide camera: a crop of a wide, static world frame that the gimbal's yaw and pitch move."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lookout.errors import ConfigError
from lookout.observations import Box
from lookout.vision.base import Frame


@dataclass(frozen=True, slots=True)
class CropView:
    """Where the crop sits in the world: integer top-left corner, and whether the world edge clamped it."""

    x0: int
    y0: int
    clamped_x: bool = False
    clamped_y: bool = False

    @property
    def clamped(self) -> bool:
        """True when the world edge stopped the crop on either axis (acts like a joint limit)."""
        return self.clamped_x or self.clamped_y


class VirtualCamera:
    """Pinhole mapping from camera yaw/pitch (deg) to a crop of the world frame.

    The world is one image plane with horizontal field of view `world_hfov_deg` centred on yaw = pitch = 0;
    the crop centre is (cx + f tan(yaw), cy + f tan(pitch)). Positive yaw turns right and positive pitch
    turns down, as in SimpleBGC.
    """

    def __init__(
        self,
        world_size: tuple[int, int],
        world_hfov_deg: float = 90.0,
        crop_size: tuple[int, int] = (640, 360),
    ) -> None:
        ww, wh = world_size
        cw, ch = crop_size
        if not 0.0 < world_hfov_deg < 180.0:
            raise ConfigError(f"world field of view must be in (0, 180) degrees, got {world_hfov_deg}")
        if cw <= 0 or ch <= 0 or cw > ww or ch > wh:
            raise ConfigError(f"crop size {cw}x{ch} must be positive and fit inside the world {ww}x{wh}")
        self.world_size = (ww, wh)
        self.crop_size = (cw, ch)
        self.focal_px = (ww / 2.0) / math.tan(math.radians(world_hfov_deg) / 2.0)
        self._centre = (ww / 2.0, wh / 2.0)

    def angles_for(self, world_x: float, world_y: float) -> tuple[float, float]:
        """The (yaw, pitch) in degrees that puts the crop centre at this world pixel."""
        cx, cy = self._centre
        f = self.focal_px
        return (math.degrees(math.atan((world_x - cx) / f)), math.degrees(math.atan((world_y - cy) / f)))

    def angle_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((yaw_min, yaw_max), (pitch_min, pitch_max)) in degrees that keep the crop inside the world."""
        ww, wh = self.world_size
        cw, ch = self.crop_size
        yaw_lo, pitch_lo = self.angles_for(cw / 2.0, ch / 2.0)
        yaw_hi, pitch_hi = self.angles_for(ww - cw / 2.0, wh - ch / 2.0)
        return (yaw_lo, yaw_hi), (pitch_lo, pitch_hi)

    def view(self, yaw_deg: float, pitch_deg: float) -> CropView:
        """The crop placement for this camera orientation, clamped to the world."""
        cx, cy = self._centre
        f = self.focal_px
        half = math.radians(89.0)
        yaw = max(-half, min(half, math.radians(yaw_deg)))
        pitch = max(-half, min(half, math.radians(pitch_deg)))
        x0, clamped_x = _clamp(
            round(cx + f * math.tan(yaw) - self.crop_size[0] / 2.0), self.world_size[0] - self.crop_size[0]
        )
        y0, clamped_y = _clamp(
            round(cy + f * math.tan(pitch) - self.crop_size[1] / 2.0), self.world_size[1] - self.crop_size[1]
        )
        return CropView(x0, y0, clamped_x, clamped_y)

    def crop(self, world: Frame, view: CropView) -> Frame:
        """The guide-camera image for `view`: a contiguous copy of that part of the world frame."""
        wh, ww = world.shape[:2]
        if (ww, wh) != self.world_size:
            expected = f"{self.world_size[0]}x{self.world_size[1]}"
            raise ConfigError(f"world frame is {ww}x{wh}, camera expects {expected}")
        cw, ch = self.crop_size
        return np.ascontiguousarray(world[view.y0 : view.y0 + ch, view.x0 : view.x0 + cw])

    @staticmethod
    def world_to_crop(box: Box, view: CropView) -> Box:
        """A world-pixel box in the crop's pixels (may lie partly or wholly outside the crop)."""
        x, y, w, h = box
        return (x - view.x0, y - view.y0, w, h)

    @staticmethod
    def crop_to_world(box: Box, view: CropView) -> Box:
        """A crop-pixel box in world pixels."""
        x, y, w, h = box
        return (x + view.x0, y + view.y0, w, h)


def _clamp(value: int, high: int) -> tuple[int, bool]:
    if value < 0:
        return 0, True
    if value > high:
        return high, True
    return value, False
