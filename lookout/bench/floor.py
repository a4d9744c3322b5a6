"""The speed floor: one full-precision tiny-YOLOv3 416 x 416 pass, timed on the machine under test."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from lookout.vision.base import Frame
from lookout.vision.detector import make_session

FLOOR_INPUT = 416
WARM_UP = 5
PASSES = 20


def floor_blob(frame: Frame, size: int = FLOOR_INPUT) -> npt.NDArray[np.float32]:
    """`frame` squashed to a 1 x 3 x size x size RGB blob in [0, 1] (content does not change the cost)."""
    image = cv2.resize(frame, (size, size), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(image[None, :, :, ::-1].transpose(0, 3, 1, 2), np.float32) / np.float32(255)


class Floor:
    """Times single passes of the fp32 detector model at 416 x 416 on `threads` intra-op threads."""

    def __init__(self, fp32_model: Path, threads: int, frame: Frame, spinning: bool = False) -> None:
        self._session = make_session(fp32_model, threads, spinning)
        self._feed = {self._session.get_inputs()[0].name: floor_blob(frame)}
        self.threads = threads
        self.samples_ms: list[float] = []

    def run(self) -> None:
        """One pass, untimed."""
        self._session.run(None, self._feed)

    def sample(self, passes: int, warm_up: int = WARM_UP) -> None:
        """`warm_up` untimed passes, then `passes` timed ones added to `samples_ms`."""
        for _ in range(warm_up):
            self.run()
        self.samples_ms += timed(self.run, passes)

    @property
    def ms(self) -> float:
        """Median of the timed passes so far."""
        return statistics.median(self.samples_ms)


def timed(call: Callable[[], object], times: int) -> list[float]:
    """Wall milliseconds of each of `times` calls."""
    out = []
    for _ in range(times):
        start = time.perf_counter()
        call()
        out.append((time.perf_counter() - start) * 1e3)
    return out
