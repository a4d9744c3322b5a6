"""int8 copies of the built models: onnxruntime static quantization, calibrated on the demo footage.

Calibration frames come from OpenCV's vtest.avi (Debian's opencv-doc, the footage `lookout demo` runs
on), pinned by its sha256; never from the benchmark footage. Every `every`-th frame calibrates, and the
frames halfway between them check the result against the fp32 model.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np
import numpy.typing as npt
import onnx

from lookout.errors import ModelBuildError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame
from lookout.vision.detector import YoloDetector
from lookout.vision.roi import ROI_SCALE, square_around

Calibrator = Literal["detector"]
FloatArray = npt.NDArray[np.float32]

ROI_INPUT = 224
"""Side of the ROI passes the detector's calibration includes (the default vision.roi_input)."""
PEOPLE_PER_FRAME = 4
"""The highest-scoring people of a calibration frame whose ROI crops calibrate."""
SAME_DETECTION_IOU = 0.5
"""An fp32 and an int8 detection of one label overlapping this much are the same detection."""
MATCH_IOU = 0.9
"""... and their boxes match when they overlap this much."""


@dataclass(frozen=True)
class Calibration:
    """The calibration footage (sources.toml `[calibration]`): a file, its sha256, the frame step, and
    the detector that finds people in it."""

    file: str
    sha256: str
    every: int
    people: str
    """The built detector that finds the people whose crops calibrate (ROI passes, embedder crops)."""

    def pins(self) -> dict[str, Any]:
        """What the manifest records of it."""
        return {"file": self.file, "sha256": self.sha256, "every": self.every, "people": self.people}


@dataclass(frozen=True)
class QuantizedSource:
    """One int8 model (a sources.toml `[[quantized]]`): its base model, calibrator and options."""

    name: str
    output: str
    base: str
    calibrator: Calibrator
    min_agreement: float
    """The build fails when the int8 model agrees with fp32 less than this on the check frames."""
    options: Mapping[str, Any] = field(default_factory=dict)
    """quantize_static settings: weight_type / activation_type (QInt8, QUInt8), per_channel,
    reduce_range, keep_float (node groups left in fp32: "heads", "first", "first:N"), percentile."""


@dataclass(frozen=True)
class Agreement:
    """How the int8 model's outputs compare with fp32's on the check frames."""

    share: float
    """Of the fp32 detections the int8 model also finds, the share whose boxes match (IoU >= 0.9)."""
    found: float
    """The share of fp32 detections the int8 model also finds (IoU >= 0.5, same label)."""
    count: int


def decode_frames(video: Path, every: int) -> tuple[list[Frame], list[Frame]]:
    """(calibration frames: every `every`-th from 0, check frames: every `every`-th from every // 2)."""
    capture = cv2.VideoCapture(str(video))
    calibrate: list[Frame] = []
    check: list[Frame] = []
    index = 0
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            if index % every == 0:
                calibrate.append(np.asarray(frame, np.uint8))
            elif index % every == every // 2:
                check.append(np.asarray(frame, np.uint8))
            index += 1
    finally:
        capture.release()
    if not calibrate or not check:
        raise ModelBuildError(f"{video}: no frames decoded for calibration")
    return calibrate, check


def people(detector: YoloDetector, frame: Frame) -> list[Box]:
    """The boxes of the PEOPLE_PER_FRAME highest-scoring people of a full-frame pass."""
    found = [d for d in detector.detect(frame) if d.label == "person"]
    return [d.box for d in sorted(found, key=lambda d: -d.score)[:PEOPLE_PER_FRAME]]


def detector_batches(detector: YoloDetector, frames: Sequence[Frame]) -> list[FloatArray]:
    """Network inputs as the detector makes them: each frame's full-frame pass, then a batch of ROI
    passes around its people."""
    out: list[FloatArray] = []
    for frame in frames:
        size = (frame.shape[1], frame.shape[0])
        out.append(detector.letterbox(frame, None, detector.input_size, square=False)[0][None])
        rois = [square_around(b, size, ROI_SCALE) for b in people(detector, frame)]
        if rois:
            out.append(np.stack([detector.letterbox(frame, r, ROI_INPUT, square=True)[0] for r in rois]))
    return out


def quantize_model(
    fp32: Path, output: Path, batches: Sequence[FloatArray], options: Mapping[str, Any]
) -> None:
    """Write the int8 (QDQ) model of `fp32` to `output`, calibrated by MinMax on `batches`."""
    from onnxruntime.quantization import (
        CalibrationDataReader,
        CalibrationMethod,
        QuantFormat,
        QuantType,
        quantize_static,
    )
    from onnxruntime.quantization.calibrate import TensorsData, save_tensors_data

    class Reader(CalibrationDataReader):  # type: ignore[misc]
        def __init__(self, name: str) -> None:
            self._feeds: Iterator[FloatArray] = iter(batches)
            self._name = name

        def get_next(self) -> dict[str, FloatArray] | None:
            batch = next(self._feeds, None)
            return None if batch is None else {self._name: batch}

    model = onnx.load(str(fp32))
    for i, node in enumerate(model.graph.node):
        node.name = node.name or f"{node.op_type.lower()}_{i}"
    keep = float_nodes(model, options.get("keep_float", ()))
    try:
        types = {
            k: QuantType[str(options.get(k, "QUInt8" if k == "activation_type" else "QInt8"))]
            for k in ("weight_type", "activation_type")
        }
    except KeyError as exc:
        raise ModelBuildError(f"unknown quantization type {exc.args[0]!r} (QInt8 or QUInt8)") from exc
    percentile = options.get("percentile")
    with tempfile.TemporaryDirectory(dir=output.parent) as tmp:
        named = Path(tmp) / "named.onnx"
        onnx.save(model, str(named))
        cache = None
        if percentile is not None:
            cache = Path(tmp) / "ranges.json"
            ranges = activation_ranges(model, batches, float(percentile))
            save_tensors_data(TensorsData(CalibrationMethod.MinMax, ranges), cache)
        quantize_static(
            str(named),
            str(output),
            None if cache else Reader(model.graph.input[0].name),
            quant_format=QuantFormat.QDQ,
            per_channel=bool(options.get("per_channel", True)),
            reduce_range=bool(options.get("reduce_range", False)),
            activation_type=types["activation_type"],
            weight_type=types["weight_type"],
            nodes_to_exclude=keep,
            calibrate_method=CalibrationMethod.MinMax,
            calibration_cache_path=cache,
        )


SAMPLES_PER_TENSOR = 1 << 18
"""Values of one tensor of one batch that its quantiles are taken over (an even stride through it)."""


def activation_ranges(
    model: onnx.ModelProto, batches: Sequence[FloatArray], percentile: float
) -> dict[str, tuple[FloatArray, FloatArray]]:
    """Per float tensor the model computes (and its input): the lowest and highest over `batches` of
    each batch's (100 - percentile) and percentile quantiles, clipping the rare outliers MinMax keeps."""
    import onnxruntime as ort

    probe = onnx.ModelProto()
    probe.CopyFrom(model)
    given = {o.name for o in probe.graph.output}
    names = [probe.graph.input[0].name] + [o for n in probe.graph.node for o in n.output if o]
    for name in names:
        if name not in given:
            probe.graph.output.append(onnx.helper.make_tensor_value_info(name, onnx.TensorProto.FLOAT, None))
    options = ort.SessionOptions()
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    options.log_severity_level = 3
    session = ort.InferenceSession(probe.SerializeToString(), options, providers=["CPUExecutionProvider"])
    outputs = [o.name for o in session.get_outputs()]
    q = np.array([1.0 - percentile / 100.0, percentile / 100.0])
    low: dict[str, float] = {}
    high: dict[str, float] = {}
    for batch in batches:
        for name, value in zip(outputs, session.run(None, {names[0]: batch}), strict=True):
            flat = np.asarray(value, np.float32).ravel()
            flat = flat[:: max(1, flat.size // SAMPLES_PER_TENSOR)]
            lo, hi = (float(v) for v in np.quantile(flat, q))
            low[name] = min(lo, low.get(name, lo))
            high[name] = max(hi, high.get(name, hi))
    return {k: (np.array(low[k], np.float32), np.array(high[k], np.float32)) for k in low}


def float_nodes(model: onnx.ModelProto, groups: Sequence[str]) -> list[str]:
    """Names of the nodes left in fp32: "heads" (the convolutions that write the outputs), "first"
    (the first convolution), "first:N" (the first N convolutions)."""
    producer = {out: node for node in model.graph.node for out in node.output}
    convs = [n.name for n in model.graph.node if n.op_type == "Conv"]
    names: list[str] = []
    for group in groups:
        kind, _, count = group.partition(":")
        if group == "heads":
            for output in model.graph.output:
                node = producer[output.name]
                while node.op_type == "Identity":
                    node = producer[node.input[0]]
                names.append(node.name)
        elif kind == "first" and (not count or (count.isdigit() and int(count) >= 1)):
            names.extend(convs[: int(count or 1)])
        else:
            raise ModelBuildError(f"keep_float: unknown node group {group!r} (heads, first or first:N)")
    return names


def detector_agreement(fp32: YoloDetector, int8: YoloDetector, frames: Sequence[Frame]) -> Agreement:
    """Detections of both models on `frames` (full-frame pass plus ROI passes around fp32's people),
    paired one to one by label and IoU."""
    pairs = total = matched = 0
    for frame in frames:
        size = (frame.shape[1], frame.shape[0])
        rois = [square_around(b, size, ROI_SCALE) for b in people(fp32, frame)]
        a, b = fp32.detect(frame, rois), int8.detect(frame, rois)
        ious = paired_ious(a, b)
        total += len(a)
        pairs += len(ious)
        matched += sum(v >= MATCH_IOU for v in ious)
    return Agreement(matched / max(pairs, 1), pairs / max(total, 1), total)


def paired_ious(a: Sequence[Detection], b: Sequence[Detection]) -> list[float]:
    """IoU of each pair of the same detection in `a` and `b`: greedy by IoU, same label, IoU >= 0.5."""
    from lookout.tracking.costs import iou_matrix

    if not a or not b:
        return []
    iou = iou_matrix([d.box for d in a], [d.box for d in b])
    iou[np.array([d.label for d in a])[:, None] != np.array([d.label for d in b])[None, :]] = 0.0
    out = []
    while iou.size and iou.max() >= SAME_DETECTION_IOU:
        i, j = np.unravel_index(int(np.argmax(iou)), iou.shape)
        out.append(float(iou[i, j]))
        iou[i, :] = 0.0
        iou[:, j] = 0.0
    return out


def quantize_and_check(
    q: QuantizedSource, fp32: Path, people_model: Path, video: Path, every: int, output: Path, threads: int
) -> Agreement:
    """Quantize `fp32` into `output` (calibrated on `video`) and check it against `fp32` on the frames
    between; ModelBuildError (and no output) when it agrees less than `q.min_agreement`."""
    calibrate, check = decode_frames(video, every)
    finder = YoloDetector(people_model, threads=threads)
    partial = output.with_name(output.name + ".part")
    quantize_model(fp32, partial, detector_batches(finder, calibrate), q.options)
    agreement = detector_agreement(finder, YoloDetector(partial, threads=threads), check)
    if agreement.share < q.min_agreement:
        partial.unlink(missing_ok=True)
        raise ModelBuildError(
            f"{q.name}: int8 agrees with fp32 on {agreement.share:.3f} of {agreement.count} check "
            f"detections, below {q.min_agreement}"
        )
    partial.replace(output)
    return agreement
