"""Darknet converter numerics: tiny random networks against an independent numpy forward pass."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import onnx
import onnxruntime as ort
import pytest

from lookout.errors import ModelBuildError
from lookout.vision.darknet import darknet_to_onnx, parse_cfg

Array = npt.NDArray[np.float32]

TINY_CFG = """
[net]
channels=3
[convolutional]
batch_normalize=1
filters=4
size=3
stride=1
pad=1
activation=leaky
[maxpool]
size=2
stride=2
[convolutional]
batch_normalize=1
filters=6
size=3
stride=1
pad=1
activation=leaky
[maxpool]
size=2
stride=1
[convolutional]
batch_normalize=1
filters=8
size=3
stride=2
pad=1
activation=leaky
[convolutional]
size=1
stride=1
pad=1
filters=14
activation=linear
[yolo]
mask = 1
anchors = 4,5, 9,12
classes=2
num=2
[route]
layers = -3
[convolutional]
batch_normalize=1
filters=3
size=1
stride=1
pad=1
activation=leaky
[upsample]
stride=2
[route]
layers = -1, 2
[convolutional]
size=1
stride=1
pad=1
filters=7
activation=linear
[yolo]
mask = 0
anchors = 4,5, 9,12
classes=2
num=2
"""

# (in_channels, filters, size, stride, batch_norm, leaky) of each convolution in TINY_CFG, in order
CONVS = [
    (3, 4, 3, 1, True, True),
    (4, 6, 3, 1, True, True),
    (6, 8, 3, 2, True, True),
    (8, 14, 1, 1, False, False),
    (8, 3, 1, 1, True, True),
    (9, 7, 1, 1, False, False),
]


def _random_weights(rng: np.random.Generator) -> tuple[bytes, list[dict[str, Array]]]:
    header = np.array([0, 2, 0], "<i4").tobytes() + np.array([12345], "<i8").tobytes()
    chunks, params = [header], []
    for c_in, n, k, _, bn, _ in CONVS:
        p: dict[str, Array] = {"bias": rng.normal(0, 0.5, n).astype(np.float32)}
        if bn:
            p["gamma"] = rng.uniform(0.5, 1.5, n).astype(np.float32)
            p["mean"] = rng.normal(0, 0.3, n).astype(np.float32)
            p["var"] = rng.uniform(0.2, 2.0, n).astype(np.float32)
        p["kernel"] = rng.normal(0, 0.4, (n, c_in, k, k)).astype(np.float32)
        order = ["bias", "gamma", "mean", "var", "kernel"] if bn else ["bias", "kernel"]
        chunks += [p[key].astype("<f4").tobytes() for key in order]
        params.append(p)
    return b"".join(chunks), params


def _conv(x: Array, kernel: Array, stride: int, pad: int) -> Array:
    _c, h, w = x.shape
    n, _, k, _ = kernel.shape
    xp = np.pad(x, ((0, 0), (pad, pad), (pad, pad)))
    oh, ow = (h + 2 * pad - k) // stride + 1, (w + 2 * pad - k) // stride + 1
    out = np.zeros((n, oh, ow), np.float64)
    for i in range(k):
        for j in range(k):
            patch = xp[:, i : i + stride * oh : stride, j : j + stride * ow : stride]
            out += np.einsum("oc,chw->ohw", kernel[:, :, i, j], patch)
    return out.astype(np.float32)


def _reference(image: Array, params: list[dict[str, Array]]) -> list[Array]:
    """Darknet semantics written out directly: BN unfolded, maxpool padding at the end with -inf."""

    def layer(x: Array, idx: int) -> Array:
        _, _, k, stride, bn, leaky = CONVS[idx]
        p = params[idx]
        y = _conv(x, p["kernel"], stride, k // 2)
        if bn:
            y = (y - p["mean"][:, None, None]) / (np.sqrt(p["var"][:, None, None]) + 1e-6)
            y = y * p["gamma"][:, None, None] + p["bias"][:, None, None]
        else:
            y = y + p["bias"][:, None, None]
        return np.where(y > 0, y, 0.1 * y) if leaky else y

    def maxpool(x: Array, stride: int) -> Array:
        _c, h, w = x.shape
        xp = np.pad(x, ((0, 0), (0, 1), (0, 1)), constant_values=-np.inf)
        oh, ow = (h + 1 - 2) // stride + 1, (w + 1 - 2) // stride + 1
        win = [
            xp[:, i : i + stride * oh : stride, j : j + stride * ow : stride] for i in (0, 1) for j in (0, 1)
        ]
        return np.max(np.stack(win), axis=0)

    x0 = layer(image, 0)
    x1 = maxpool(x0, 2)
    x2 = layer(x1, 1)
    x3 = maxpool(x2, 1)
    x4 = layer(x3, 2)
    head1 = layer(x4, 3)
    x7 = layer(x4, 4)  # route -3 from layer 7 goes back to layer 4
    x8 = np.repeat(np.repeat(x7, 2, axis=1), 2, axis=2)
    x9 = np.concatenate([x8, x2], axis=0)
    head2 = layer(x9, 5)
    return [head1, head2]


@pytest.mark.parametrize(("height", "width"), [(16, 16), (24, 40)])
def test_converted_network_matches_numpy_reference(height: int, width: int) -> None:
    rng = np.random.default_rng(7)
    weights, params = _random_weights(rng)
    model = darknet_to_onnx(TINY_CFG, weights, ["a", "b"])
    session = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
    image = rng.uniform(0, 1, (2, 3, height, width)).astype(np.float32)
    outputs = session.run(None, {"image": image})
    for n in range(2):
        expected = _reference(image[n], params)
        assert [o.shape[1:] for o in outputs] == [e.shape for e in expected]
        for got, want in zip(outputs, expected, strict=True):
            np.testing.assert_allclose(got[n], want, rtol=1e-4, atol=1e-4)


def test_yolo_heads_are_recorded_in_metadata() -> None:
    weights, _ = _random_weights(np.random.default_rng(1))
    meta = {p.key: p.value for p in darknet_to_onnx(TINY_CFG, weights, ["a", "b"]).metadata_props}
    assert '"anchors": [[9.0, 12.0]]' in meta["yolo_heads"]
    assert meta["class_names"] == '["a", "b"]'


def test_anchor_masks_replace_the_cfg_masks() -> None:
    weights, _ = _random_weights(np.random.default_rng(1))
    model = darknet_to_onnx(TINY_CFG, weights, ["a", "b"], anchor_masks=[[0], [1]])
    meta = {p.key: p.value for p in model.metadata_props}
    assert meta["yolo_heads"].index("[[4.0, 5.0]]") < meta["yolo_heads"].index("[[9.0, 12.0]]")
    with pytest.raises(ModelBuildError, match="names an anchor"):
        darknet_to_onnx(TINY_CFG, weights, anchor_masks=[[0], [2]])
    with pytest.raises(ModelBuildError, match="anchor_masks"):
        darknet_to_onnx(TINY_CFG, weights, anchor_masks=[[0]])


def test_weights_that_do_not_fit_the_cfg_are_refused() -> None:
    weights, _ = _random_weights(np.random.default_rng(1))
    with pytest.raises(ModelBuildError, match="left over"):
        darknet_to_onnx(TINY_CFG, weights + b"\0" * 8)
    with pytest.raises(ModelBuildError, match="ends before"):
        darknet_to_onnx(TINY_CFG, weights[:-8])


def test_cfg_errors_name_the_line() -> None:
    with pytest.raises(ModelBuildError, match="line 3"):
        darknet_to_onnx("[net]\nchannels=3\n[shortcut]\nfrom=-3\n", b"\0" * 20)
    with pytest.raises(ModelBuildError, match=r"\[net\]"):
        parse_cfg("[convolutional]\nfilters=3\n")


def test_model_passes_the_onnx_checker() -> None:
    weights, _ = _random_weights(np.random.default_rng(2))
    onnx.checker.check_model(darknet_to_onnx(TINY_CFG, weights))
