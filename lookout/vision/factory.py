"""Load the default detector and embedder that Settings describe, from the built model files."""

from __future__ import annotations

from pathlib import Path

from lookout.errors import ConfigError
from lookout.settings import Settings
from lookout.vision.base import Embedder
from lookout.vision.build import model_file
from lookout.vision.detector import YoloDetector
from lookout.vision.embedders import CnnEmbedder, FusedEmbedder, HistogramEmbedder

DETECTOR_MODEL = "yolov3-tiny"
EMBEDDER_MODEL = "mobilenetv2-embedder"
FUSED_WEIGHTS = (0.5, 0.5)
"""(histogram, CNN) weights of the fused embedder, chosen by `lookout bench embed`."""


def precise(model: str, precision: str) -> str:
    """The name of `model`'s build at `precision` (fp32: the converted model itself)."""
    return model if precision == "fp32" else f"{model}-{precision}"


def detector_models(precision: str) -> tuple[str, str]:
    """(full-frame pass model, ROI pass model) of the detector at `precision`: "mixed" is the int8
    full-frame pass with fp32 ROI passes."""
    if precision == "mixed":
        return precise(DETECTOR_MODEL, "int8"), DETECTOR_MODEL
    model = precise(DETECTOR_MODEL, precision)
    return model, model


def detector_files(settings: Settings, precision: str) -> tuple[Path, Path | None]:
    """The built files of `detector_models(precision)`, the second None when it is the first."""
    full, roi = detector_models(precision)
    return model_file(settings, full), (model_file(settings, roi) if roi != full else None)


def load_detector(settings: Settings) -> YoloDetector:
    """The tiny-YOLOv3 detector with the vision settings; ModelError when the model is not built."""
    v = settings.vision
    full, roi = detector_files(settings, v.precision)
    return YoloDetector(
        full,
        roi_model_path=roi,
        input_size=v.detector_input,
        roi_input_size=v.roi_input,
        threads=v.threads,
        score_threshold=v.score_threshold,
        roi_score_threshold=v.roi_score_threshold,
        nms_iou=v.nms_iou,
        spinning=v.spinning,
    )


def load_embedder(settings: Settings, kind: str | None = None) -> Embedder:
    """The appearance embedder `kind` (default: settings.vision.embedder): histogram, cnn or fused."""
    v = settings.vision
    kind = kind or v.embedder
    if kind not in ("histogram", "cnn", "fused"):
        raise ConfigError(f"vision.embedder: unknown embedder {kind!r} (histogram, cnn or fused)")
    if kind == "histogram":
        return HistogramEmbedder()
    path = model_file(settings, EMBEDDER_MODEL)
    cnn = CnnEmbedder(path, v.embedder_input, v.embedder_threads or v.threads, v.spinning)
    return cnn if kind == "cnn" else FusedEmbedder([HistogramEmbedder(), cnn], FUSED_WEIGHTS)
