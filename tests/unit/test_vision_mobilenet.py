"""MobileNetV2 builder and legacy .pt reader: a tiny random network in the legacy layout, checked in numpy."""

from __future__ import annotations

import io
import pickle
import sys
import types
from collections import OrderedDict
from typing import Any

import numpy as np
import numpy.typing as npt
import onnxruntime as ort
import pytest

from lookout.errors import ModelBuildError
from lookout.vision.mobilenet import BN_EPS, IMAGENET_MEAN, IMAGENET_STD, block_strides, mobilenetv2_to_onnx
from lookout.vision.torch_legacy import LEGACY_MAGIC, read_legacy_state_dict

Array = npt.NDArray[Any]


def _tiny_state(rng: np.random.Generator) -> OrderedDict[str, Array]:
    """A MobileNetV2 layout (features.0 .. features.18) with a few channels per layer."""
    state: OrderedDict[str, Array] = OrderedDict()

    def conv_bn(conv: str, bn: str, c_out: int, c_in_per_group: int, k: int) -> None:
        state[f"{conv}.weight"] = rng.normal(0, 0.5, (c_out, c_in_per_group, k, k)).astype(np.float32)
        state[f"{bn}.weight"] = rng.uniform(0.5, 1.5, c_out).astype(np.float32)
        state[f"{bn}.bias"] = rng.normal(0, 0.2, c_out).astype(np.float32)
        state[f"{bn}.running_mean"] = rng.normal(0, 0.2, c_out).astype(np.float32)
        state[f"{bn}.running_var"] = rng.uniform(0.5, 1.5, c_out).astype(np.float32)
        state[f"{bn}.num_batches_tracked"] = np.array(10, np.int64)

    conv_bn("features.0.0", "features.0.1", 4, 3, 3)
    c = 4
    outs = [4, 6, 6, 6, 6, 6, 8, 8, 8, 8, 8, 8, 8, 10, 10, 10, 12]
    for i, c_out in enumerate(outs, start=1):
        p = f"features.{i}.conv"
        if i == 1:  # expansion 1: depthwise then projection
            conv_bn(f"{p}.0", f"{p}.1", c, 1, 3)
            conv_bn(f"{p}.3", f"{p}.4", c_out, c, 1)
        else:
            hidden = 2 * c
            conv_bn(f"{p}.0", f"{p}.1", hidden, c, 1)
            conv_bn(f"{p}.3", f"{p}.4", hidden, 1, 3)
            conv_bn(f"{p}.6", f"{p}.7", c_out, hidden, 1)
        c = c_out
    conv_bn("features.18.0", "features.18.1", 16, c, 1)
    return state


def _conv(x: Array, w: Array, stride: int, groups: int) -> Array:
    _c_in, h, wd = x.shape
    n, cpg, k, _ = w.shape
    pad = k // 2
    xp = np.pad(x, ((0, 0), (pad, pad), (pad, pad)))
    oh, ow = (h + 2 * pad - k) // stride + 1, (wd + 2 * pad - k) // stride + 1
    out = np.zeros((n, oh, ow))
    per_group = n // groups
    for o in range(n):
        g = o // per_group
        for ci in range(cpg):
            for i in range(k):
                for j in range(k):
                    out[o] += (
                        w[o, ci, i, j]
                        * xp[g * cpg + ci, i : i + stride * oh : stride, j : j + stride * ow : stride]
                    )
    return out


def _reference(image: Array, s: OrderedDict[str, Array]) -> Array:
    def cbr(x: Array, conv: str, bn: str, stride: int, relu: bool) -> Array:
        w = s[f"{conv}.weight"]
        groups = w.shape[0] if w.shape[1] == 1 else 1
        y = _conv(x, w, stride, groups)
        y = (y - s[f"{bn}.running_mean"][:, None, None]) / np.sqrt(
            s[f"{bn}.running_var"][:, None, None] + BN_EPS
        )
        y = y * s[f"{bn}.weight"][:, None, None] + s[f"{bn}.bias"][:, None, None]
        return np.clip(y, 0, 6) if relu else y

    x = (image - np.array(IMAGENET_MEAN)[:, None, None]) / np.array(IMAGENET_STD)[:, None, None]
    x = cbr(x, "features.0.0", "features.0.1", 2, True)
    for i, stride in enumerate(block_strides(), start=1):
        p = f"features.{i}.conv"
        if i == 1:
            y = cbr(cbr(x, f"{p}.0", f"{p}.1", stride, True), f"{p}.3", f"{p}.4", 1, False)
        else:
            y = cbr(x, f"{p}.0", f"{p}.1", 1, True)
            y = cbr(cbr(y, f"{p}.3", f"{p}.4", stride, True), f"{p}.6", f"{p}.7", 1, False)
        x = x + y if stride == 1 and x.shape == y.shape else y
    x = cbr(x, "features.18.0", "features.18.1", 1, True)
    return np.asarray(x.mean(axis=(1, 2)))


class _Storage:
    def __init__(self, key: str, kind: type, data: Array) -> None:
        self.key, self.kind, self.data = key, kind, data


def _write_legacy(state: OrderedDict[str, Array], monkeypatch: pytest.MonkeyPatch) -> bytes:
    """Serialise `state` the way torch < 1.6 did, using stand-in torch globals."""
    torch_mod = types.ModuleType("torch")
    utils_mod = types.ModuleType("torch._utils")

    def _rebuild_tensor_v2(*args: Any) -> None:
        raise AssertionError("never called while writing")

    _rebuild_tensor_v2.__module__ = "torch._utils"
    _rebuild_tensor_v2.__qualname__ = "_rebuild_tensor_v2"
    utils_mod._rebuild_tensor_v2 = _rebuild_tensor_v2  # type: ignore[attr-defined]
    kinds = {}
    for name in ("FloatStorage", "LongStorage"):
        kinds[name] = type(name, (), {"__module__": "torch"})
        setattr(torch_mod, name, kinds[name])
    monkeypatch.setitem(sys.modules, "torch", torch_mod)
    monkeypatch.setitem(sys.modules, "torch._utils", utils_mod)

    class _Tensor:
        def __init__(
            self, storage: _Storage, offset: int, size: tuple[int, ...], stride: tuple[int, ...]
        ) -> None:
            self.args = (storage, offset, size, stride, False, OrderedDict())

        def __reduce__(self) -> Any:
            return (_rebuild_tensor_v2, self.args)

    storages: list[_Storage] = []
    tensors: OrderedDict[str, _Tensor] = OrderedDict()
    for name, value in state.items():
        kind = kinds["LongStorage" if value.dtype == np.int64 else "FloatStorage"]
        if value.ndim == 4 and value.shape[2] == 3:  # store transposed, as a non-contiguous view
            data = np.ascontiguousarray(value.transpose(1, 0, 2, 3)).ravel()
            c_out, _c_in = value.shape[:2]
            stride = (9, c_out * 9, 3, 1)
        else:
            data, stride = value.ravel(), tuple(int(s // value.itemsize) for s in value.strides)
        offset = 2  # leading padding elements in the storage
        data = np.concatenate([np.zeros(offset, data.dtype), data])
        storage = _Storage(str(1000 + len(storages)), kind, data)
        storages.append(storage)
        tensors[name] = _Tensor(storage, offset, value.shape, stride)

    class _Pickler(pickle.Pickler):
        def persistent_id(self, obj: Any) -> Any:
            if isinstance(obj, _Storage):
                return ("storage", obj.kind, obj.key, "cpu", obj.data.size, None)
            return None

    out = io.BytesIO()
    for item in (LEGACY_MAGIC, 1001, {"protocol_version": 1001, "little_endian": True}):
        pickle.dump(item, out, protocol=2)
    _Pickler(out, protocol=2).dump(tensors)
    pickle.dump([s.key for s in storages], out, protocol=2)
    for s in storages:
        out.write(np.array([s.data.size], "<i8").tobytes())
        out.write(s.data.astype(s.data.dtype.newbyteorder("<")).tobytes())
    return out.getvalue()


def test_legacy_reader_restores_every_tensor(monkeypatch: pytest.MonkeyPatch) -> None:
    state = _tiny_state(np.random.default_rng(3))
    loaded = read_legacy_state_dict(_write_legacy(state, monkeypatch))
    assert list(loaded) == list(state)
    for name, value in state.items():
        assert loaded[name].dtype == value.dtype
        np.testing.assert_array_equal(loaded[name], value)


def test_legacy_reader_refuses_other_globals() -> None:
    evil = io.BytesIO()
    pickle.dump(LEGACY_MAGIC, evil, protocol=2)
    pickle.dump(1001, evil, protocol=2)
    pickle.dump({}, evil, protocol=2)
    evil.write(b"\x80\x02cos\nsystem\nq\x00X\x04\x00\x00\x00trueq\x01\x85q\x02Rq\x03.")
    with pytest.raises(ModelBuildError, match=r"refusing to load global os\.system"):
        read_legacy_state_dict(evil.getvalue())
    with pytest.raises(ModelBuildError, match="magic"):
        read_legacy_state_dict(pickle.dumps(12, protocol=2))


@pytest.mark.parametrize(("height", "width"), [(32, 32), (64, 32)])
def test_mobilenet_graph_matches_numpy_reference(height: int, width: int) -> None:
    state = _tiny_state(np.random.default_rng(5))
    model = mobilenetv2_to_onnx(state)
    session = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
    image = np.random.default_rng(6).uniform(0, 1, (2, 3, height, width)).astype(np.float32)
    (got,) = session.run(None, {"image": image})
    assert got.shape == (2, 16)
    for n in range(2):
        np.testing.assert_allclose(
            got[n], _reference(image[n].astype(np.float64), state), rtol=1e-3, atol=1e-3
        )


def test_mobilenet_refuses_unknown_layers() -> None:
    state = _tiny_state(np.random.default_rng(5))
    state["classifier.1.weight"] = np.zeros((3, 16), np.float32)
    with pytest.raises(ModelBuildError, match="classifier"):
        mobilenetv2_to_onnx(state)
