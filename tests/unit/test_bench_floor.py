"""The speed floor: a 416 x 416 RGB blob of the frame, timed passes collected after a warm-up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx

from lookout.bench.floor import FLOOR_INPUT, Floor, floor_blob
from lookout.vision.darknet import darknet_to_onnx

CFG = (
    "[net]\nchannels=3\n[convolutional]\nfilters=24\nsize=1\nstride=1\npad=1\nactivation=linear\n"
    "[yolo]\nmask=0,1,2\nanchors=20,40, 40,80, 80,160\nclasses=3\nnum=3\n"
)
WEIGHTS = (
    np.array([0, 2, 0], "<i4").tobytes() + np.zeros(1, "<i8").tobytes() + np.zeros(24 * 4, "<f4").tobytes()
)


def test_blob_is_the_frame_squashed_to_416_rgb_in_unit_range() -> None:
    frame = np.zeros((360, 640, 3), np.uint8)
    frame[..., 2] = 255  # red in BGR
    blob = floor_blob(frame)
    assert blob.shape == (1, 3, FLOOR_INPUT, FLOOR_INPUT)
    assert blob.dtype == np.float32
    np.testing.assert_allclose(blob[0, 0], 1.0)
    np.testing.assert_allclose(blob[0, 1:], 0.0)


def test_each_sample_call_adds_its_timed_passes(tmp_path: Path) -> None:
    path = tmp_path / "one.onnx"
    onnx.save(darknet_to_onnx(CFG, WEIGHTS), str(path))
    floor = Floor(path, 1, np.zeros((90, 160, 3), np.uint8))
    floor.sample(3, warm_up=1)
    floor.sample(2, warm_up=0)
    assert len(floor.samples_ms) == 5
    assert min(floor.samples_ms) <= floor.ms <= max(floor.samples_ms)
