"""tiny-YOLOv3 on onnxruntime: a full-frame pass plus batched region-of-interest passes, merged by NMS."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import onnxruntime as ort

from lookout.errors import ModelError, VisionError
from lookout.observations import Box, Detection
from lookout.vision.base import Frame
from lookout.vision.roi import touches_inner_edge

DEFAULT_CLASSES = ("person", "bicycle", "car")
STRIDE = 32
PAD_VALUE = 127
EDGE_MARGIN = 0.01
"""An ROI detection within this fraction of the crop side of an inner crop edge is cut off: dropped."""

MAX_ROI_BATCH = 4
"""ROI passes run in batches of at most this many, so the largest input (and onnxruntime's memory
arena, which keeps its high-water mark) is bounded and can be reserved up front (`reserve`)."""
MAX_LOG_SCALE = 8.0
"""Box size logits are capped here (a box at most e^8 anchors wide) so exp cannot overflow."""

FloatArray = npt.NDArray[np.float32]


def make_session(model_path: Path, threads: int, spinning: bool = False) -> ort.InferenceSession:
    """An onnxruntime CPU session with explicit intra-op threads and spinning; ModelError if unloadable."""
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    options.add_session_config_entry("session.intra_op.allow_spinning", "1" if spinning else "0")
    options.log_severity_level = 3
    if not model_path.is_file():
        raise ModelError(f"{model_path}: model file missing (run `lookout models build`)")
    try:
        return ort.InferenceSession(str(model_path), options, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own untyped errors
        raise ModelError(f"{model_path}: cannot load model: {exc}") from exc


@dataclass(frozen=True)
class _Placement:
    """Where one network input came from: input pixel p maps to frame pixel origin + (p - pad) / scale."""

    origin: tuple[float, float]
    pad: tuple[float, float]
    scale: float
    roi: Box | None


@dataclass(frozen=True)
class _Head:
    anchors: FloatArray  # (A, 2) in input pixels
    classes: int


class YoloDetector:
    """The Detector: people, bicycles and cars from a Darknet-converted YOLO ONNX model."""

    def __init__(
        self,
        model_path: Path,
        input_size: int = 416,
        roi_input_size: int = 224,
        threads: int = 2,
        score_threshold: float = 0.25,
        roi_score_threshold: float = 0.1,
        nms_iou: float = 0.45,
        classes: Sequence[str] = DEFAULT_CLASSES,
        spinning: bool = False,
        roi_model_path: Path | None = None,
    ) -> None:
        for name, size in (("input_size", input_size), ("roi_input_size", roi_input_size)):
            if size <= 0 or size % STRIDE:
                raise VisionError(f"detector {name} must be a positive multiple of {STRIDE}, got {size}")
        self.input_size = input_size
        self.roi_input_size = roi_input_size
        self.score_threshold = score_threshold
        self.roi_score_threshold = roi_score_threshold
        self.nms_iou = nms_iou
        self.session = make_session(model_path, threads, spinning)
        self.roi_session = make_session(roi_model_path, threads, spinning) if roi_model_path else self.session
        """The ROI passes' session: the full-frame pass's unless a separate `roi_model_path` is given."""
        meta = self.session.get_modelmeta().custom_metadata_map
        try:
            heads = json.loads(meta["yolo_heads"])
            names = json.loads(meta["class_names"])
        except (KeyError, ValueError) as exc:
            raise ModelError(f"{model_path}: no YOLO metadata (rebuild with `lookout models build`)") from exc
        self._heads = [_Head(np.asarray(h["anchors"], np.float32), int(h["classes"])) for h in heads]
        unknown = [c for c in classes if c not in names]
        if unknown:
            raise VisionError(f"detector classes {unknown} are not among the model's classes")
        self.labels = list(classes)
        self._class_ids = np.array([names.index(c) for c in classes])
        self._input_name = self.session.get_inputs()[0].name

    def detect(self, frame: Frame, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        """Detections in frame pixels from a full-frame pass (unless disabled) and one pass per ROI."""
        boxes: list[FloatArray] = []
        scores: list[FloatArray] = []
        labels: list[npt.NDArray[np.int64]] = []
        if full_frame:
            blob, place = self.letterbox(frame, None, self.input_size, square=False)
            outputs = self._run(self.session, blob[None])
            self._collect(outputs, blob.shape[1], [place], frame, boxes, scores, labels)
        for start in range(0, len(rois), MAX_ROI_BATCH):
            chunk = rois[start : start + MAX_ROI_BATCH]
            batch = [self.letterbox(frame, roi, self.roi_input_size, square=True) for roi in chunk]
            blobs = np.stack([b for b, _ in batch])
            self._collect(
                self._run(self.roi_session, blobs),
                blobs.shape[2],
                [p for _, p in batch],
                frame,
                boxes,
                scores,
                labels,
            )
        if not boxes:
            return []
        return self._merge(np.concatenate(boxes), np.concatenate(scores), np.concatenate(labels))

    def reserve(self) -> None:
        """Run the largest ROI batch once, so onnxruntime's arena reaches its working size now rather
        than minutes into a take, when a frame first needs that many regions (the full-frame pass's
        size follows the camera and is reached on the first frame)."""
        side = self.roi_input_size
        blobs = np.zeros((MAX_ROI_BATCH, 3, side, side), np.float32)
        for _ in range(2):  # the second run of a shape allocates its planned memory pattern
            self._run(self.roi_session, blobs)

    def _run(self, session: ort.InferenceSession, blobs: FloatArray) -> list[FloatArray]:
        outputs = session.run(None, {self._input_name: blobs})
        return [np.asarray(o, dtype=np.float32) for o in outputs]

    def letterbox(
        self, frame: Frame, roi: Box | None, size: int, square: bool
    ) -> tuple[FloatArray, _Placement]:
        """The network input of one pass: `roi` (None: the frame) scaled to `size` on its long side,
        padded to a square or to the stride, RGB in [0, 1]; and where it came from."""
        fh, fw = frame.shape[:2]
        if roi is None:
            x0, y0, x1, y1 = 0, 0, fw, fh
        else:
            x0, y0 = max(0, int(roi[0])), max(0, int(roi[1]))
            x1, y1 = min(fw, int(roi[0] + roi[2])), min(fh, int(roi[1] + roi[3]))
        if x1 - x0 < 2 or y1 - y0 < 2:
            raise VisionError(f"region of interest {roi} lies outside the {fw}x{fh} frame")
        crop = frame[y0:y1, x0:x1]
        ch, cw = crop.shape[:2]
        scale = min(size / cw, size / ch)
        nw, nh = max(1, round(cw * scale)), max(1, round(ch * scale))
        if square:
            canvas_w = canvas_h = size
        else:
            canvas_w, canvas_h = (math.ceil(v / STRIDE) * STRIDE for v in (nw, nh))
        px, py = (canvas_w - nw) // 2, (canvas_h - nh) // 2
        canvas = np.full((canvas_h, canvas_w, 3), PAD_VALUE, dtype=np.uint8)
        interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
        canvas[py : py + nh, px : px + nw] = cv2.resize(crop, (nw, nh), interpolation=interp)
        blob = canvas[:, :, ::-1].transpose(2, 0, 1).astype(np.float32) * np.float32(1.0 / 255.0)
        return blob, _Placement((float(x0), float(y0)), (float(px), float(py)), scale, roi)

    def _collect(
        self,
        outputs: list[FloatArray],
        input_height: int,
        places: list[_Placement],
        frame: Frame,
        boxes: list[FloatArray],
        scores: list[FloatArray],
        labels: list[npt.NDArray[np.int64]],
    ) -> None:
        fh, fw = frame.shape[:2]
        for i, place in enumerate(places):
            threshold = self.score_threshold if place.roi is None else self.roi_score_threshold
            b, s, k = self._decode([o[i] for o in outputs], input_height, threshold)
            if not len(s):
                continue
            b[:, 0] = (b[:, 0] - place.pad[0]) / place.scale + place.origin[0]
            b[:, 1] = (b[:, 1] - place.pad[1]) / place.scale + place.origin[1]
            b[:, 2:] /= place.scale
            if place.roi is not None:
                margin = EDGE_MARGIN * max(place.roi[2], place.roi[3])
                keep = np.array(
                    [not touches_inner_edge(tuple(row), place.roi, (fw, fh), margin) for row in b.tolist()],
                    dtype=bool,
                )
                b, s, k = b[keep], s[keep], k[keep]
            x0 = np.clip(b[:, 0], 0, fw)
            y0 = np.clip(b[:, 1], 0, fh)
            b[:, 2] = np.clip(b[:, 0] + b[:, 2], 0, fw) - x0
            b[:, 3] = np.clip(b[:, 1] + b[:, 3], 0, fh) - y0
            b[:, 0], b[:, 1] = x0, y0
            boxes.append(b)
            scores.append(s)
            labels.append(k)

    def _decode(
        self, heads: list[FloatArray], input_height: int, threshold: float
    ) -> tuple[FloatArray, FloatArray, npt.NDArray[np.int64]]:
        """Boxes (x, y, w, h in input pixels), scores and label indices above threshold, over all heads."""
        out_b, out_s, out_k = [], [], []
        for raw, head in zip(heads, self._heads, strict=True):
            n_anchor = len(head.anchors)
            gh, gw = raw.shape[1:]
            stride = input_height / gh
            t = raw.reshape(n_anchor, 5 + head.classes, gh, gw)
            objectness = _sigmoid(t[:, 4])
            class_prob = _sigmoid(t[:, 5 + self._class_ids])
            score = objectness[:, None] * class_prob  # (A, K, gh, gw)
            a, k, gy, gx = np.nonzero(score > threshold)
            if not len(a):
                continue
            cx = (_sigmoid(t[a, 0, gy, gx]) + gx) * stride
            cy = (_sigmoid(t[a, 1, gy, gx]) + gy) * stride
            w = np.exp(np.minimum(t[a, 2, gy, gx], MAX_LOG_SCALE)) * head.anchors[a, 0]
            h = np.exp(np.minimum(t[a, 3, gy, gx], MAX_LOG_SCALE)) * head.anchors[a, 1]
            out_b.append(np.stack([cx - w / 2, cy - h / 2, w, h], axis=1).astype(np.float32))
            out_s.append(score[a, k, gy, gx].astype(np.float32))
            out_k.append(k.astype(np.int64))
        if not out_b:
            return np.zeros((0, 4), np.float32), np.zeros(0, np.float32), np.zeros(0, np.int64)
        return np.concatenate(out_b), np.concatenate(out_s), np.concatenate(out_k)

    def _merge(self, boxes: FloatArray, scores: FloatArray, labels: npt.NDArray[np.int64]) -> list[Detection]:
        keep = cv2.dnn.NMSBoxesBatched(boxes.tolist(), scores.tolist(), labels.tolist(), 0.0, self.nms_iou)
        order = sorted((int(i) for i in np.asarray(keep).reshape(-1)), key=lambda i: -float(scores[i]))
        out = []
        for i in order:
            x, y, w, h = (float(v) for v in boxes[i])
            out.append(Detection((x, y, w, h), float(scores[i]), self.labels[int(labels[i])]))
        return out


def _sigmoid(x: FloatArray) -> FloatArray:
    return np.asarray(1.0 / (1.0 + np.exp(-np.clip(x, -60.0, 60.0))), dtype=np.float32)
