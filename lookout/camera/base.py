"""The guide camera interface: an async stream of timestamped BGR frames."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import NamedTuple, Protocol

from lookout.vision.base import Frame


class CameraFrame(NamedTuple):
    """One guide-camera image (BGR uint8, h x w x 3) captured at clock time `t` (s)."""

    t: float
    image: Frame


class GuideCamera(Protocol):
    """A guide camera; iterating `frames()` opens it and leaving the iteration releases it."""

    name: str

    def frames(self) -> AsyncIterator[CameraFrame]:
        """Frames as they arrive; CameraError when the camera cannot be opened or is lost."""
        ...
