"""Enrollment: which detection an operator's box or pointed-at spot means (the paper's setup step)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.tracking import costs

Point = tuple[float, float]


def select_enrollment(
    detections: Sequence[Detection], box: Box | None = None, point: Point | None = None, min_iou: float = 0.3
) -> int | None:
    """Index of the detection best fitting an enrollment `box` (highest IoU, None below `min_iou`:
    enroll the box itself) or holding `point` (the smallest such box; DataError when none does)."""
    if (box is None) == (point is None):
        raise DataError("enrollment needs exactly one of a box or a point")
    boxes = np.array([d.box for d in detections], dtype=np.float64).reshape(-1, 4)
    if box is not None:
        iou = costs.iou_matrix([box], boxes)[0]
        return int(iou.argmax()) if iou.size and iou.max() >= min_iou else None
    assert point is not None
    px, py = point
    inside = (boxes[:, 0] <= px) & (px <= boxes[:, 0] + boxes[:, 2])
    inside &= (boxes[:, 1] <= py) & (py <= boxes[:, 1] + boxes[:, 3])
    if not inside.any():
        raise DataError(f"no detection contains the enrollment point {point}")
    area = np.where(inside, boxes[:, 2] * boxes[:, 3], np.inf)
    return int(area.argmin())
