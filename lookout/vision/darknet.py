"""Darknet cfg + weights to ONNX: the layers tiny-YOLOv3 uses, batch-norm folded into the convolutions."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import onnx

from lookout.errors import ModelBuildError
from lookout.vision.onnx_build import GraphBuilder

BN_EPS = 1e-6
"""Darknet normalises with (x - mean) / (sqrt(var) + 1e-6)."""

LEAKY_SLOPE = 0.1


@dataclass(frozen=True)
class Section:
    """One `[type]` block of a Darknet cfg and its options, in file order."""

    kind: str
    options: dict[str, str] = field(default_factory=dict)
    line: int = 0

    def integer(self, key: str, default: int | None = None) -> int:
        """An integer option; a missing one without default is a build error naming the section."""
        raw = self.options.get(key)
        if raw is None:
            if default is None:
                raise ModelBuildError(f"cfg line {self.line}: [{self.kind}] lacks '{key}'")
            return default
        try:
            return int(raw)
        except ValueError as exc:
            raise ModelBuildError(
                f"cfg line {self.line}: [{self.kind}] {key}={raw!r} is not an integer"
            ) from exc

    def integers(self, key: str) -> list[int]:
        """A comma-separated list of integers."""
        raw = self.options.get(key, "")
        try:
            return [int(v) for v in raw.split(",") if v.strip()]
        except ValueError as exc:
            raise ModelBuildError(f"cfg line {self.line}: [{self.kind}] {key}={raw!r} is not a list") from exc


@dataclass(frozen=True)
class YoloHead:
    """What a decoder needs of one `[yolo]` layer: its anchors (input pixels) and class count."""

    anchors: list[tuple[float, float]]
    classes: int


def parse_cfg(text: str) -> list[Section]:
    """The sections of a Darknet cfg file; `[net]` comes first."""
    sections: list[Section] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]"):
                raise ModelBuildError(f"cfg line {number}: malformed section header {line!r}")
            sections.append(Section(line[1:-1].strip(), {}, number))
        elif "=" in line and sections:
            key, value = line.split("=", 1)
            sections[-1].options[key.strip()] = value.strip()
        else:
            raise ModelBuildError(f"cfg line {number}: cannot parse {line!r}")
    if not sections or sections[0].kind not in ("net", "network"):
        raise ModelBuildError("cfg does not start with a [net] section")
    return sections


def _weights_offset(data: bytes) -> int:
    if len(data) < 16:
        raise ModelBuildError("weights file is too short for its header")
    major, minor, _ = np.frombuffer(data, dtype="<i4", count=3)
    return 20 if major * 10 + minor >= 2 else 16


class _WeightReader:
    def __init__(self, data: bytes) -> None:
        self.values = np.frombuffer(data, dtype="<f4", offset=_weights_offset(data))
        self.pos = 0

    def take(self, count: int) -> npt.NDArray[np.float32]:
        if self.pos + count > self.values.size:
            raise ModelBuildError("weights file ends before the network does (cfg and weights differ)")
        out = self.values[self.pos : self.pos + count].astype(np.float32)
        self.pos += count
        return out


def darknet_to_onnx(
    cfg_text: str,
    weights: bytes,
    class_names: Sequence[str] = (),
    anchor_masks: Sequence[Sequence[int]] | None = None,
) -> onnx.ModelProto:
    """An ONNX model with input `image` (N x 3 x H x W, RGB in [0, 1]) and one raw output per yolo layer.

    H and W are dynamic (multiples of the network stride). The yolo heads' anchors and class counts are
    stored as JSON in the model metadata under `yolo_heads`, the class names under `class_names`.
    `anchor_masks`, one list per yolo layer, replaces the cfg's `mask` lines (for weights trained with
    other masks than their cfg states).
    """
    sections = parse_cfg(cfg_text)
    g = GraphBuilder("darknet")
    reader = _WeightReader(weights)
    channels = sections[0].integer("channels", 3)
    outputs: list[str] = []
    out_channels: list[int] = []
    heads: list[YoloHead] = []
    x, c = "image", channels
    for section in sections[1:]:
        kind = section.kind
        if kind == "convolutional":
            x, c = _convolutional(g, reader, section, x, c)
        elif kind == "maxpool":
            size, stride = section.integer("size", 2), section.integer("stride", 2)
            padding = section.integer("padding", size - 1)
            begin = padding // 2
            x = g.op(
                "MaxPool",
                [x],
                "pool",
                kernel_shape=[size, size],
                strides=[stride, stride],
                pads=[begin, begin, padding - begin, padding - begin],
            )
        elif kind == "upsample":
            stride = section.integer("stride", 2)
            scales = g.const("scales", np.array([1, 1, stride, stride], dtype=np.float32))
            x = g.op(
                "Resize",
                [x, "", scales],
                "up",
                mode="nearest",
                coordinate_transformation_mode="asymmetric",
                nearest_mode="floor",
            )
        elif kind == "route":
            here = len(outputs)
            picks = [i if i >= 0 else here + i for i in section.integers("layers")]
            if not picks or any(not 0 <= i < here for i in picks):
                raise ModelBuildError(f"cfg line {section.line}: route to a layer that does not exist")
            if len(picks) == 1:
                x = outputs[picks[0]]
            else:
                x = g.op("Concat", [outputs[i] for i in picks], "route", axis=1)
            c = sum(out_channels[i] for i in picks)
        elif kind == "yolo":
            anchors = section.integers("anchors")
            pairs = [(float(anchors[2 * i]), float(anchors[2 * i + 1])) for i in range(len(anchors) // 2)]
            mask = section.integers("mask") or list(range(len(pairs)))
            if anchor_masks is not None:
                if len(heads) >= len(anchor_masks):
                    raise ModelBuildError(f"only {len(anchor_masks)} anchor_masks for more yolo layers")
                mask = list(anchor_masks[len(heads)])
            if any(not 0 <= i < len(pairs) for i in mask):
                raise ModelBuildError(f"cfg line {section.line}: mask {mask} names an anchor not listed")
            heads.append(YoloHead([pairs[i] for i in mask], section.integer("classes")))
            x = g.op("Identity", [x], "head")
        else:
            raise ModelBuildError(f"cfg line {section.line}: layer type [{kind}] is not supported")
        outputs.append(x)
        out_channels.append(c)
    if reader.pos != reader.values.size:
        raise ModelBuildError(
            f"weights file has {reader.values.size - reader.pos} values left over (cfg and weights differ)"
        )
    head_outputs = [outputs[i] for i, s in enumerate(sections[1:]) if s.kind == "yolo"]
    meta = {
        "yolo_heads": json.dumps([{"anchors": h.anchors, "classes": h.classes} for h in heads]),
        "class_names": json.dumps(list(class_names)),
    }
    return g.model([("image", channels)], [(name, 4) for name in head_outputs], meta)


def _convolutional(
    g: GraphBuilder, reader: _WeightReader, section: Section, x: str, c_in: int
) -> tuple[str, int]:
    filters, size = section.integer("filters"), section.integer("size", 1)
    stride = section.integer("stride", 1)
    pad = size // 2 if section.integer("pad", 0) else section.integer("padding", 0)
    groups = section.integer("groups", 1)
    if section.integer("batch_normalize", 0):
        beta, gamma, mean, var = (reader.take(filters) for _ in range(4))
        kernel = reader.take(filters * (c_in // groups) * size * size)
        scale = np.asarray(gamma / (np.sqrt(var) + BN_EPS), np.float32)
        bias = np.asarray(beta - mean * scale, np.float32)
    else:
        bias = reader.take(filters)
        kernel = reader.take(filters * (c_in // groups) * size * size)
        scale = np.ones(filters, dtype=np.float32)
    weight = kernel.reshape(filters, c_in // groups, size, size) * scale[:, None, None, None]
    y = g.conv(x, weight.astype(np.float32), bias.astype(np.float32), stride, pad, groups)
    activation = section.options.get("activation", "linear")
    if activation == "leaky":
        y = g.op("LeakyRelu", [y], "leaky", alpha=LEAKY_SLOPE)
    elif activation != "linear":
        raise ModelBuildError(f"cfg line {section.line}: activation {activation!r} is not supported")
    return y, filters
