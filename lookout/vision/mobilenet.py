"""MobileNetV2 features + global mean pool (1280-d) as ONNX, from a torchvision-style state dict."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
import onnx

from lookout.errors import ModelBuildError
from lookout.vision.onnx_build import GraphBuilder

BN_EPS = 1e-5
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

INVERTED_RESIDUAL_SETTING = (
    (1, 16, 1, 1),
    (6, 24, 2, 2),
    (6, 32, 3, 2),
    (6, 64, 4, 2),
    (6, 96, 3, 1),
    (6, 160, 3, 2),
    (6, 320, 1, 1),
)
"""(expansion t, output channels c, repeats n, first stride s) per stage, as in the MobileNetV2 paper."""

StateDict = Mapping[str, npt.NDArray[Any]]


def block_strides() -> list[int]:
    """The stride of each inverted-residual block, in order (features.1 onwards)."""
    return [s if i == 0 else 1 for _, _, n, s in INVERTED_RESIDUAL_SETTING for i in range(n)]


class _Weights:
    """The state dict, remembering which tensors the builder has read."""

    def __init__(self, state: StateDict) -> None:
        self.state = state
        self.used: set[str] = set()

    def __getitem__(self, key: str) -> npt.NDArray[Any]:
        if key not in self.state:
            raise ModelBuildError(f"MobileNetV2 state dict lacks {key}")
        self.used.add(key)
        return self.state[key]

    def conv_indices(self, prefix: str) -> list[int]:
        """Indices i of the 4-D `{prefix}.{i}.weight` tensors (the convolutions of a block), in order."""
        found = set()
        for key, value in self.state.items():
            rest = key[len(prefix) + 1 :]
            if key.startswith(prefix + ".") and rest.endswith(".weight") and value.ndim == 4:
                found.add(int(rest.split(".")[0]))
        return sorted(found)


def fold_bn(weights: _Weights, conv: str, bn: str) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """The weight and bias of bias-free convolution `conv` followed by batch norm `bn`, folded together."""
    weight = weights[f"{conv}.weight"].astype(np.float32)
    gamma, beta = weights[f"{bn}.weight"], weights[f"{bn}.bias"]
    mean, var = weights[f"{bn}.running_mean"], weights[f"{bn}.running_var"]
    scale = (gamma / np.sqrt(var + BN_EPS)).astype(np.float32)
    return weight * scale[:, None, None, None], (beta - mean * scale).astype(np.float32)


def mobilenetv2_to_onnx(state: StateDict) -> onnx.ModelProto:
    """ONNX model: input `image` (N x 3 x H x W, RGB in [0, 1]) to output `embedding` (N x 1280, not unit)."""
    g = GraphBuilder("mobilenetv2")
    weights = _Weights(state)
    mean = g.const("mean", np.array(IMAGENET_MEAN, np.float32).reshape(1, 3, 1, 1))
    std = g.const("std", np.array(IMAGENET_STD, np.float32).reshape(1, 3, 1, 1))
    x = g.op("Div", [g.op("Sub", ["image", mean]), std], "normalised")
    x = _conv_bn(g, weights, x, "features.0.0", "features.0.1", stride=2, relu6=True)
    for index, stride in enumerate(block_strides(), start=1):
        x = _inverted_residual(g, weights, x, f"features.{index}.conv", stride)
    last = len(block_strides()) + 1
    x = _conv_bn(g, weights, x, f"features.{last}.0", f"features.{last}.1", stride=1, relu6=True)
    pooled = g.op("GlobalAveragePool", [x], "pool")
    g.nodes.append(onnx.helper.make_node("Flatten", [pooled], ["embedding"], axis=1))
    leftover = [k for k in state if k not in weights.used and not k.endswith("num_batches_tracked")]
    if leftover:
        raise ModelBuildError(f"MobileNetV2 state dict has tensors the network does not use: {leftover[:5]}")
    dim = weights[f"features.{last}.0.weight"].shape[0]
    return g.model([("image", 3)], [("embedding", 2)], {"embedding_dim": str(dim)})


def _conv_bn(g: GraphBuilder, weights: _Weights, x: str, conv: str, bn: str, stride: int, relu6: bool) -> str:
    weight, bias = fold_bn(weights, conv, bn)
    depthwise = weight.shape[1] == 1 and weight.shape[0] > 1
    y = g.conv(x, weight, bias, stride, weight.shape[2] // 2, weight.shape[0] if depthwise else 1)
    if relu6:
        lo, hi = g.const("zero", np.array(0, np.float32)), g.const("six", np.array(6, np.float32))
        y = g.op("Clip", [y, lo, hi], "relu6")
    return y


def _inverted_residual(g: GraphBuilder, weights: _Weights, x: str, prefix: str, stride: int) -> str:
    """Optional 1x1 expansion, 3x3 depthwise (strided), linear 1x1 projection; residual when shapes allow."""
    layers = weights.conv_indices(prefix)
    if len(layers) not in (2, 3):
        raise ModelBuildError(f"{prefix}: expected 2 or 3 convolutions, found {len(layers)}")
    first = weights.state[f"{prefix}.{layers[0]}.weight"]
    c_in = first.shape[0] if first.shape[1] == 1 else first.shape[1]
    y = x
    for n, i in enumerate(layers):
        depthwise = weights.state[f"{prefix}.{i}.weight"].shape[1] == 1
        y = _conv_bn(
            g,
            weights,
            y,
            f"{prefix}.{i}",
            f"{prefix}.{i + 1}",
            stride=stride if depthwise else 1,
            relu6=n < len(layers) - 1,
        )
    if stride == 1 and c_in == weights.state[f"{prefix}.{layers[-1]}.weight"].shape[0]:
        y = g.op("Add", [x, y], "residual")
    return y
