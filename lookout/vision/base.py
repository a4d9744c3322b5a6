"""The small interfaces every detector and appearance embedder implements."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

from lookout.observations import Box, Detection

Frame = npt.NDArray[np.uint8]
"""A BGR image, H x W x 3, as OpenCV delivers it."""


class Detector(Protocol):
    """Finds people, bicycles and cars in a frame."""

    def detect(self, frame: Frame) -> list[Detection]:
        """Detections in frame pixels, after non-maximum suppression."""
        ...


class Embedder(Protocol):
    """Turns image regions into L2-normalised appearance encodings."""

    dim: int

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> npt.NDArray[np.float32]:
        """One unit-length row of `dim` floats per box (shape len(boxes) x dim)."""
        ...


def reserve_memory(model: object) -> None:
    """Have a detector or embedder reserve its inference memory now, if it has any to reserve."""
    reserve = getattr(model, "reserve", None)
    if callable(reserve):
        reserve()
