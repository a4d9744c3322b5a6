"""Camera motion between frames, so that predicted boxes move with the camera before association.

From the image (global motion compensation as BoT-SORT does it): corners tracked by pyramidal
Lucas-Kanade optical flow on a downscaled grey frame, people's boxes masked out, and a rotation +
scale + translation fitted with RANSAC (cv2.estimateAffinePartial2D). (From the gimbal's measured
rotation and the guide camera's focal length is not done: the daemon does not pass them to the tracker.)
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from lookout.observations import Box
from lookout.vision.base import Frame

Affine = npt.NDArray[np.float64]
"""2 x 3: maps a pixel of the previous frame to where it is in this one."""

IDENTITY: Affine = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def warp_point(x: float, y: float, motion: Affine) -> tuple[float, float]:
    """Where pixel (x, y) of the previous frame is in this one."""
    return (
        float(motion[0, 0] * x + motion[0, 1] * y + motion[0, 2]),
        float(motion[1, 0] * x + motion[1, 1] * y + motion[1, 2]),
    )


def warp_vector(v: tuple[float, float], motion: Affine) -> tuple[float, float]:
    """A displacement of the previous frame as seen in this one (rotation and scale only)."""
    return (
        float(motion[0, 0] * v[0] + motion[0, 1] * v[1]),
        float(motion[1, 0] * v[0] + motion[1, 1] * v[1]),
    )


def scale_of(motion: Affine) -> float:
    """The zoom of a rotation + scale + translation (1 when the camera does not zoom)."""
    return float(np.sqrt(abs(np.linalg.det(motion[:, :2]))))


def warp_box(box: Box, motion: Affine) -> Box:
    """An (x, y, w, h) box moved with the camera: its centre warped, its size scaled."""
    x, y, w, h = box
    cx, cy = warp_point(x + w / 2.0, y + h / 2.0, motion)
    s = scale_of(motion)
    return (cx - w * s / 2.0, cy - h * s / 2.0, w * s, h * s)


class CameraMotion:
    """Estimates the camera's motion between consecutive frames from the images.

    Frames are shrunk to `width` pixels wide; a fit with fewer than `min_inliers` RANSAC inliers, or
    one that scales by more than `max_zoom` per frame, is taken as no motion (a cut, a blur, a face
    filling the frame), which is what the tracker assumed without compensation.
    """

    def __init__(
        self, width: int = 320, corners: int = 200, min_inliers: int = 12, max_zoom: float = 0.2
    ) -> None:
        self.width = width
        self.corners = corners
        self.min_inliers = min_inliers
        self.max_zoom = max_zoom
        self._previous: Frame | None = None
        self._points: npt.NDArray[np.float32] | None = None

    def update(self, frame: Frame, people: Sequence[Box] = ()) -> Affine:
        """The motion from the last frame given to this one, in this frame's pixels (identity first)."""
        grey, scale = self._shrink(frame)
        previous, points = self._previous, self._points
        mask = np.full(grey.shape, 255, np.uint8)
        for x, y, w, h in people:
            x0, y0 = max(int(x * scale), 0), max(int(y * scale), 0)
            mask[y0 : max(int((y + h) * scale) + 1, y0), x0 : max(int((x + w) * scale) + 1, x0)] = 0
        self._previous = grey
        corners = cv2.goodFeaturesToTrack(grey, self.corners, 0.01, 8, mask=mask)
        self._points = None if corners is None else np.asarray(corners, dtype=np.float32)
        if (
            previous is None
            or points is None
            or len(points) < self.min_inliers
            or previous.shape != grey.shape
        ):
            return IDENTITY.copy()
        moved, status, _ = cv2.calcOpticalFlowPyrLK(previous, grey, points, None)
        ok = status.reshape(-1) == 1
        if int(ok.sum()) < self.min_inliers:
            return IDENTITY.copy()
        fit, inliers = cv2.estimateAffinePartial2D(points[ok], moved[ok], method=cv2.RANSAC)
        if fit is None or inliers is None or int(inliers.sum()) < self.min_inliers:
            return IDENTITY.copy()
        motion = np.asarray(fit, dtype=np.float64)
        if abs(scale_of(motion) - 1.0) > self.max_zoom:
            return IDENTITY.copy()
        motion[:, 2] /= scale  # translation back to full-size pixels (rotation and scale are unitless)
        return motion

    def _shrink(self, frame: Frame) -> tuple[Frame, float]:
        grey = cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_BGR2GRAY)
        scale = min(1.0, self.width / float(grey.shape[1]))
        if scale < 1.0:
            size = (self.width, max(round(grey.shape[0] * scale), 1))
            grey = cv2.resize(grey, size, interpolation=cv2.INTER_AREA)
        return np.asarray(grey), scale
