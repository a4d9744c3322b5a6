"""Model-free embedder and fusion on synthetic frames; the embedder factory's errors."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

from lookout.errors import ConfigError, VisionError
from lookout.settings import load_settings
from lookout.vision.embedders import FusedEmbedder, HistogramEmbedder
from lookout.vision.factory import load_embedder


def _person(
    frame: npt.NDArray[np.uint8], x: int, shirt: tuple[int, int, int], trousers: tuple[int, int, int]
) -> None:
    frame[20:50, x : x + 30] = (200, 180, 160)  # head and shoulders
    frame[50:90, x : x + 30] = shirt
    frame[90:140, x : x + 30] = trousers


def test_histogram_tells_clothes_apart_and_ignores_position() -> None:
    frame = np.full((160, 300, 3), 90, np.uint8)
    _person(frame, 10, (0, 0, 220), (80, 40, 0))  # red shirt, dark blue trousers (BGR)
    _person(frame, 110, (220, 0, 0), (80, 40, 0))  # blue shirt
    _person(frame, 210, (0, 0, 220), (80, 40, 0))  # red shirt again
    rows = HistogramEmbedder().embed(frame, [(10, 20, 30, 120), (110, 20, 30, 120), (210, 20, 30, 120)])
    np.testing.assert_allclose(np.linalg.norm(rows, axis=1), 1.0, atol=1e-6)
    assert float(rows[0] @ rows[2]) == pytest.approx(1.0, abs=1e-5)
    assert float(rows[0] @ rows[1]) < 0.9


def test_boxes_partly_or_wholly_outside_the_frame_still_embed() -> None:
    frame = np.full((100, 100, 3), 50, np.uint8)
    rows = HistogramEmbedder().embed(frame, [(-20, -20, 50, 50), (150, 150, 10, 10), (10, 10, 0, 0)])
    assert rows.shape == (3, HistogramEmbedder().dim)
    assert np.all(np.isfinite(rows))


class _Constant:
    """A stand-in embedder that returns fixed unit rows."""

    def __init__(self, rows: npt.NDArray[np.float32]) -> None:
        self.rows = rows
        self.dim = rows.shape[1]

    def embed(self, frame: npt.NDArray[np.uint8], boxes: object) -> npt.NDArray[np.float32]:
        return self.rows


def test_fused_cosine_is_the_weighted_mean_of_the_parts() -> None:
    a = _Constant(np.array([[1, 0], [0.6, 0.8]], np.float32))  # cosine 0.6
    b = _Constant(np.array([[1, 0, 0], [0, 1, 0]], np.float32))  # cosine 0.0
    fused = FusedEmbedder([a, b], [3.0, 1.0]).embed(np.zeros((4, 4, 3), np.uint8), [(0, 0, 1, 1)] * 2)
    assert fused.shape == (2, 5)
    assert float(fused[0] @ fused[1]) == pytest.approx(0.75 * 0.6)
    with pytest.raises(VisionError):
        FusedEmbedder([a, b], [1.0])


def test_unknown_embedder_kind_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown embedder"):
        load_embedder(load_settings(), "sift")


def test_a_fused_embedder_reserves_the_memory_of_the_parts_that_have_any() -> None:
    reserved: list[str] = []

    class Reserving(HistogramEmbedder):
        def reserve(self) -> None:
            reserved.append("cnn")

    fused = FusedEmbedder([HistogramEmbedder(), Reserving()], [0.5, 0.5])
    fused.reserve()  # the histogram part has nothing to reserve
    assert reserved == ["cnn"]
