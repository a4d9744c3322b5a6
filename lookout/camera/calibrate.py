"""Guide-camera calibration from chessboard views (OpenCV): the focal length behind the controller FOV."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np

from lookout.errors import DataError
from lookout.vision.base import Frame

MIN_VIEWS = 5
"""Fewer chessboard views than this cannot pin the focal length down; 10-20 from varied angles is better."""


@dataclass(frozen=True, slots=True)
class Calibration:
    """The camera matrix's focal lengths and principal point (pixels) at frame size (w, h)."""

    frame_size: tuple[int, int]
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...]
    rms_px: float  # reprojection error
    views: int

    @property
    def focal_px(self) -> float:
        """The horizontal focal length: the settings' camera.focal_px (with focal_width = the frame width)."""
        return self.fx

    @property
    def hfov_deg(self) -> float:
        """The horizontal field of view."""
        return math.degrees(2.0 * math.atan(self.frame_size[0] / 2.0 / self.fx))

    @property
    def vfov_deg(self) -> float:
        """The vertical field of view."""
        return math.degrees(2.0 * math.atan(self.frame_size[1] / 2.0 / self.fy))

    def toml(self) -> str:
        """The settings lines for this calibration."""
        return f"[camera]\nfocal_px = {self.fx:.1f}\nfocal_width = {self.frame_size[0]}\n"


def find_board(image: Frame, inner: tuple[int, int]) -> np.ndarray | None:
    """The chessboard's inner corners (refined to sub-pixel), or None where the board is not found whole."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    found, corners = cv2.findChessboardCorners(gray, inner, flags=cv2.CALIB_CB_ADAPTIVE_THRESH)
    if not found:
        return None
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    return cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria)


def calibrate(images: Iterable[Frame], inner: tuple[int, int], square: float = 1.0) -> Calibration:
    """Calibrate from views of a chessboard with `inner` (columns, rows) inner corners; DataError when too
    few views show the whole board or the frames differ in size."""
    board = np.zeros((inner[0] * inner[1], 3), np.float32)
    board[:, :2] = np.mgrid[0 : inner[0], 0 : inner[1]].T.reshape(-1, 2) * square
    object_points, image_points = [], []
    size: tuple[int, int] | None = None
    seen = 0
    for image in images:
        seen += 1
        h, w = image.shape[:2]
        if size is None:
            size = (w, h)
        elif size != (w, h):
            raise DataError(f"calibration frames differ in size: {size[0]}x{size[1]} and {w}x{h}")
        corners = find_board(image, inner)
        if corners is not None:
            object_points.append(board)
            image_points.append(corners)
    if size is None or len(image_points) < MIN_VIEWS:
        raise DataError(
            f"the {inner[0]}x{inner[1]} chessboard was found whole in {len(image_points)} of {seen} frames; "
            f"need at least {MIN_VIEWS} (check --board counts inner corners, not squares)"
        )
    rms, matrix, dist, _, _ = cv2.calibrateCamera(object_points, image_points, size, None, None)
    return Calibration(
        size,
        float(matrix[0, 0]),
        float(matrix[1, 1]),
        float(matrix[0, 2]),
        float(matrix[1, 2]),
        tuple(float(d) for d in dist.ravel()),
        float(rms),
        len(image_points),
    )
