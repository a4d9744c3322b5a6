"""Detector decode, letterbox mapping, ROI cut-off and cross-pass NMS, with crafted network outputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import onnx
import pytest

from lookout.errors import ModelError, VisionError
from lookout.vision import detector as detector_module
from lookout.vision.darknet import darknet_to_onnx
from lookout.vision.detector import MAX_ROI_BATCH, YoloDetector

# one yolo head of stride 32 (five stride-2 pools), 3 anchors, 3 classes
CFG = (
    "[net]\nchannels=3\n"
    + "[maxpool]\nsize=2\nstride=2\n" * 5
    + (
        "[convolutional]\nfilters=24\nsize=1\nstride=1\npad=1\nactivation=linear\n"
        "[yolo]\nmask=0,1,2\nanchors=20,40, 40,80, 80,160\nclasses=3\nnum=3\n"
    )
)
ANCHORS = [(20, 40), (40, 80), (80, 160)]
Array = npt.NDArray[np.float32]


@pytest.fixture
def model_path(tmp_path: Path) -> Path:
    weights = np.array([0, 2, 0], "<i4").tobytes() + np.zeros(1, "<i8").tobytes()
    weights += np.zeros(24 + 24 * 3, "<f4").tobytes()
    path = tmp_path / "tiny.onnx"
    onnx.save(darknet_to_onnx(CFG, weights, ["person", "bicycle", "car"]), str(path))
    return path


def _head(grid: tuple[int, int], cells: list[tuple[int, int, int, int, float]]) -> Array:
    """A raw head (1, 24, gh, gw) that is silent except for (anchor, class, gx, gy, logit) cells."""
    gh, gw = grid
    t = np.zeros((3, 8, gh, gw), np.float32)
    t[:, 4:] = -20.0
    for anchor, cls, gx, gy, logit in cells:
        t[anchor, 4, gy, gx] = 20.0
        t[anchor, 5 + cls, gy, gx] = logit
    return t.reshape(1, 24, gh, gw)


def test_box_maps_back_through_the_letterbox(model_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    det = YoloDetector(model_path, input_size=416, threads=1)
    frame = np.zeros((360, 640, 3), np.uint8)  # letterboxed to 416 x 234 inside a 416 x 256 input
    seen: list[tuple[int, ...]] = []

    def fake_run(session: object, blobs: Array) -> list[Array]:
        seen.append(blobs.shape)
        return [_head((8, 13), [(1, 0, 6, 3, 20.0)])]

    monkeypatch.setattr(det, "_run", fake_run)
    (d,) = det.detect(frame)
    assert seen == [(1, 3, 256, 416)]
    scale, pad_y = 416 / 640, (256 - 234) // 2
    cx, cy = 6.5 * 32, 3.5 * 32
    expected = ((cx - 20) / scale, (cy - 40 - pad_y) / scale, 40 / scale, 80 / scale)
    np.testing.assert_allclose(d.box, expected, atol=1.0)
    assert d.label == "person"
    assert d.score == pytest.approx(1.0, abs=1e-6)


def test_roi_passes_are_batched_cut_boxes_dropped_and_duplicates_merged(
    model_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    det = YoloDetector(model_path, input_size=416, roi_input_size=224, threads=1)
    frame = np.zeros((360, 640, 3), np.uint8)
    rois = [(100.0, 50.0, 224.0, 224.0), (400.0, 100.0, 224.0, 224.0)]
    calls: list[tuple[int, ...]] = []

    def fake_run(session: object, blobs: Array) -> list[Array]:
        calls.append(blobs.shape)
        if blobs.shape[0] == 1:  # full frame: a car whose box equals the first ROI's person box
            return [_head((8, 13), [(1, 2, 6, 3, 20.0)])]
        first = _head((7, 7), [(1, 0, 3, 3, 2.0), (1, 2, 3, 3, 20.0)])  # person, and the car again
        second = _head((7, 7), [(1, 0, 0, 3, 20.0)])  # touches the second ROI's inner left edge
        return [np.concatenate([first, second])]

    monkeypatch.setattr(det, "_run", fake_run)
    found = det.detect(frame, rois)
    assert calls == [(1, 3, 256, 416), (2, 3, 224, 224)]
    labels = sorted(d.label for d in found)
    assert labels == ["car", "car", "person"]  # the ROI's car and the full frame's car are far apart
    person = next(d for d in found if d.label == "person")
    np.testing.assert_allclose(person.box, (100 + 3.5 * 32 - 20, 50 + 3.5 * 32 - 40, 40, 80), atol=1.0)
    assert person.score == pytest.approx(1 / (1 + np.exp(-2.0)), abs=1e-4)


def test_nms_keeps_the_best_of_overlapping_boxes(model_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    det = YoloDetector(model_path, input_size=224, threads=1, nms_iou=0.3)
    frame = np.zeros((224, 224, 3), np.uint8)
    monkeypatch.setattr(
        det, "_run", lambda session, blobs: [_head((7, 7), [(1, 0, 3, 3, 20.0), (2, 0, 3, 3, 0.5)])]
    )
    found = det.detect(frame)
    assert len(found) == 2  # anchors 40x80 and 80x160 on one cell: IoU 0.25, below the NMS IoU
    monkeypatch.setattr(
        det, "_run", lambda session, blobs: [_head((7, 7), [(2, 0, 3, 3, 20.0), (2, 0, 4, 3, 0.5)])]
    )  # 80x160 boxes one cell (32 px) apart: IoU 0.43
    (best,) = det.detect(frame)
    assert best.score > 0.99


def test_bad_arguments_are_refused(model_path: Path, tmp_path: Path) -> None:
    with pytest.raises(VisionError, match="multiple of 32"):
        YoloDetector(model_path, input_size=400)
    with pytest.raises(VisionError, match="classes"):
        YoloDetector(model_path, classes=["person", "zebra"])
    with pytest.raises(ModelError, match="lookout models build"):
        YoloDetector(tmp_path / "missing.onnx")
    det = YoloDetector(model_path, threads=1)
    with pytest.raises(VisionError, match="outside"):
        det.detect(np.zeros((100, 100, 3), np.uint8), [(500.0, 500.0, 50.0, 50.0)], full_frame=False)


def test_roi_passes_run_on_their_own_model_when_given(
    model_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The mixed precision: one model for the full-frame pass, another for the ROI passes."""
    roi_model = tmp_path / "roi.onnx"
    roi_model.write_bytes(model_path.read_bytes())
    det = YoloDetector(model_path, input_size=416, roi_input_size=224, threads=1, roi_model_path=roi_model)
    assert det.roi_session is not det.session
    single = YoloDetector(model_path, threads=1)
    assert single.roi_session is single.session
    runs: list[tuple[str, int]] = []

    def fake_run(session: object, blobs: Array) -> list[Array]:
        runs.append(("roi" if session is det.roi_session else "full", blobs.shape[0]))
        return [_head((8, 13) if blobs.shape[0] == 1 and blobs.shape[2] == 256 else (7, 7), [])]

    monkeypatch.setattr(det, "_run", fake_run)
    det.detect(np.zeros((360, 640, 3), np.uint8), [(100.0, 50.0, 224.0, 224.0)])
    assert runs == [("full", 1), ("roi", 1)]


def test_roi_passes_run_in_bounded_batches_and_reserve_runs_the_largest_twice(
    model_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # onnxruntime's arena keeps its high-water mark: a batch larger than any before it grows the
    # process for good, so batches are bounded and the largest is run (twice: the second run of a shape
    # allocates its memory pattern) before the first frame.
    det = YoloDetector(model_path, input_size=416, roi_input_size=224, threads=1)
    real_run = det._run
    shapes: list[tuple[int, ...]] = []

    def recording_run(session: object, blobs: Array) -> list[Array]:
        shapes.append(blobs.shape)
        return real_run(session, blobs)  # type: ignore[arg-type]

    monkeypatch.setattr(det, "_run", recording_run)
    det.reserve()
    assert shapes == [(MAX_ROI_BATCH, 3, 224, 224)] * 2
    shapes.clear()
    frame = np.random.default_rng(0).integers(0, 255, (360, 640, 3), np.uint8)
    rois = [(40.0 * k, 50.0, 224.0, 224.0) for k in range(2 * MAX_ROI_BATCH + 1)]
    found = det.detect(frame, rois, full_frame=False)
    assert [s[0] for s in shapes] == [MAX_ROI_BATCH, MAX_ROI_BATCH, 1]
    monkeypatch.setattr(detector_module, "MAX_ROI_BATCH", 100)
    assert det.detect(frame, rois, full_frame=False) == found, "batching does not change what is found"
