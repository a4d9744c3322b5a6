"""Appearance embedders: the MobileNetV2 CNN, a model-free colour histogram, and their weighted fusion."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from lookout.errors import VisionError
from lookout.observations import Box
from lookout.vision.base import Embedder, Frame, reserve_memory
from lookout.vision.detector import make_session

FloatArray = npt.NDArray[np.float32]

BODY_PARTS = ((0.0, 0.3), (0.3, 0.6), (0.6, 1.0))
"""Horizontal stripes of a person box (fractions of its height): head and shoulders, torso, legs."""

CENTRE_WIDTH = 0.7
"""Only the central fraction of a box's width is described, to leave out background at the sides."""


def unit_rows(x: FloatArray) -> FloatArray:
    """Rows scaled to unit length (zero rows stay zero)."""
    norms = np.linalg.norm(x, axis=1, keepdims=True)
    return np.asarray(x / np.maximum(norms, 1e-12), dtype=np.float32)


def crop(frame: Frame, box: Box, width_fraction: float = 1.0) -> Frame:
    """The pixels of `box` (its central `width_fraction` of width) clipped to the frame, at least 2x2."""
    fh, fw = frame.shape[:2]
    x, y, w, h = box
    cx = x + w / 2.0
    w = w * width_fraction
    x0 = int(np.clip(np.floor(cx - w / 2.0), 0, fw - 2))
    y0 = int(np.clip(np.floor(y), 0, fh - 2))
    x1 = int(np.clip(np.ceil(cx + w / 2.0), x0 + 2, fw))
    y1 = int(np.clip(np.ceil(y + h), y0 + 2, fh))
    return frame[y0:y1, x0:x1]


class CnnEmbedder:
    """MobileNetV2 (ImageNet) global features of each box, resized to `input_size` (h, w), batched."""

    kind = "cnn"
    """Names the scale of this embedder's distances (the tracker's appearance gates are keyed by it)."""

    def __init__(
        self,
        model_path: Path,
        input_size: tuple[int, int] = (128, 64),
        threads: int = 2,
        spinning: bool = False,
        max_batch: int = 16,
    ) -> None:
        self.session = make_session(model_path, threads, spinning)
        self.input_size = input_size
        self.max_batch = max_batch
        self._input = self.session.get_inputs()[0].name
        self.dim = int(self.session.get_modelmeta().custom_metadata_map.get("embedding_dim", "1280"))

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> FloatArray:
        """One unit row per box."""
        if not boxes:
            return np.zeros((0, self.dim), np.float32)
        blob = self.blob(frame, boxes)
        out = [
            np.asarray(self.session.run(None, {self._input: blob[i : i + self.max_batch]})[0], np.float32)
            for i in range(0, len(blob), self.max_batch)
        ]
        return unit_rows(np.concatenate(out))

    def reserve(self) -> None:
        """Run one full batch, so onnxruntime's arena reaches its working size now rather than minutes
        into a take, when a frame first has that many boxes to embed (it keeps its high-water mark)."""
        h, w = self.input_size
        blob = np.zeros((self.max_batch, 3, h, w), np.float32)
        for _ in range(2):  # the second run of a shape allocates its planned memory pattern
            self.session.run(None, {self._input: blob})

    def blob(self, frame: Frame, boxes: Sequence[Box]) -> FloatArray:
        """The network input of `boxes`: each crop resized to `input_size`, RGB in [0, 1], NCHW."""
        h, w = self.input_size
        crops = [cv2.resize(crop(frame, b), (w, h), interpolation=cv2.INTER_AREA) for b in boxes]
        return np.stack(crops)[..., ::-1].transpose(0, 3, 1, 2).astype(np.float32) * np.float32(1 / 255)


class HistogramEmbedder:
    """HSV colour histograms per body part (hue x saturation, plus value), square-rooted, unit length.

    The square root makes the cosine of two encodings their Bhattacharyya coefficient.
    """

    kind = "histogram"

    def __init__(self, hue_bins: int = 8, sat_bins: int = 4, val_bins: int = 4) -> None:
        self.hue_bins, self.sat_bins, self.val_bins = hue_bins, sat_bins, val_bins
        self.dim = len(BODY_PARTS) * (hue_bins * sat_bins + val_bins)

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> FloatArray:
        """One unit row per box."""
        rows = np.zeros((len(boxes), self.dim), np.float32)
        for i, box in enumerate(boxes):
            hsv = cv2.cvtColor(np.ascontiguousarray(crop(frame, box, CENTRE_WIDTH)), cv2.COLOR_BGR2HSV)
            rows[i] = self._describe(np.asarray(hsv, np.uint8))
        return unit_rows(np.sqrt(rows))

    def _describe(self, hsv: Frame) -> FloatArray:
        height = hsv.shape[0]
        parts = []
        for top, bottom in BODY_PARTS:
            part = hsv[int(top * height) : max(int(bottom * height), int(top * height) + 1)]
            hs = cv2.calcHist([part], [0, 1], None, [self.hue_bins, self.sat_bins], [0, 180, 0, 256])
            v = cv2.calcHist([part], [2], None, [self.val_bins], [0, 256])
            hist = np.concatenate([hs.ravel(), v.ravel()])
            parts.append(hist / max(float(part.shape[0] * part.shape[1]), 1.0))
        return np.concatenate(parts).astype(np.float32)


class FusedEmbedder:
    """Weighted concatenation of unit rows: the fused cosine is the weighted mean of the parts' cosines."""

    kind = "fused"

    def __init__(self, parts: Sequence[Embedder], weights: Sequence[float]) -> None:
        if len(parts) != len(weights) or not parts or any(w < 0 for w in weights) or sum(weights) <= 0:
            raise VisionError("fused embedder needs one non-negative weight per part, not all zero")
        total = float(sum(weights))
        self.parts = list(parts)
        self._scales = [float(np.sqrt(w / total)) for w in weights]
        self.dim = sum(p.dim for p in parts)

    def reserve(self) -> None:
        """Reserve each part's working memory (see CnnEmbedder.reserve)."""
        for part in self.parts:
            reserve_memory(part)

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> FloatArray:
        """One unit row per box."""
        blocks = [p.embed(frame, boxes) * s for p, s in zip(self.parts, self._scales, strict=True)]
        return unit_rows(np.concatenate(blocks, axis=1))
