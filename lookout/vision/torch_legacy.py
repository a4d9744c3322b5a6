"""Read a PyTorch legacy-format (pre-1.6, not zip) state dict into numpy arrays, without torch.

Layout: five pickles (magic number, protocol version, system info, the state dict, the storage keys),
then for each storage key in that order an int64 element count and the raw little-endian data.
"""

from __future__ import annotations

import io
import pickle
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from lookout.errors import ModelBuildError

LEGACY_MAGIC = 0x1950A86A20F9469CFC6C
LEGACY_PROTOCOL = 1001

STORAGE_DTYPES = {
    "FloatStorage": "<f4",
    "DoubleStorage": "<f8",
    "HalfStorage": "<f2",
    "LongStorage": "<i8",
    "IntStorage": "<i4",
    "ShortStorage": "<i2",
    "CharStorage": "i1",
    "ByteStorage": "u1",
    "BoolStorage": "?",
}


@dataclass(frozen=True)
class _StorageType:
    name: str


@dataclass(frozen=True)
class _Storage:
    key: str
    dtype: str


@dataclass(frozen=True)
class _TensorRef:
    storage: _Storage
    offset: int
    size: tuple[int, ...]
    stride: tuple[int, ...]


def _rebuild_tensor_v2(
    storage: _Storage, offset: int, size: tuple[int, ...], stride: tuple[int, ...], *_: Any
) -> _TensorRef:
    return _TensorRef(storage, int(offset), tuple(size), tuple(stride))


class _Unpickler(pickle.Unpickler):
    """Allows only the handful of globals a legacy state dict uses; anything else is refused."""

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) == ("collections", "OrderedDict"):
            return OrderedDict
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor_v2
        if module == "torch" and name in STORAGE_DTYPES:
            return _StorageType(name)
        raise ModelBuildError(f"legacy .pt: refusing to load global {module}.{name}")

    def persistent_load(self, pid: Any) -> Any:
        if not (isinstance(pid, tuple) and len(pid) >= 3 and pid[0] == "storage"):
            raise ModelBuildError(f"legacy .pt: unexpected persistent id {pid!r}")
        storage_type = pid[1]
        if not isinstance(storage_type, _StorageType):
            raise ModelBuildError(f"legacy .pt: unexpected storage type {storage_type!r}")
        return _Storage(str(pid[2]), STORAGE_DTYPES[storage_type.name])


def read_legacy_state_dict(data: bytes) -> dict[str, npt.NDArray[Any]]:
    """The tensors of a legacy .pt state dict, by name, as numpy arrays (copied, C-contiguous)."""
    stream = io.BytesIO(data)

    def load() -> Any:
        try:
            return _Unpickler(stream).load()
        except (pickle.UnpicklingError, EOFError, AttributeError, IndexError, TypeError) as exc:
            raise ModelBuildError(f"legacy .pt: cannot read pickle: {exc}") from exc

    if load() != LEGACY_MAGIC:
        raise ModelBuildError(
            "not a PyTorch legacy file (bad magic number; zip-format files are not supported)"
        )
    if load() != LEGACY_PROTOCOL:
        raise ModelBuildError("legacy .pt: unsupported protocol version")
    info = load()
    if isinstance(info, dict) and not info.get("little_endian", True):
        raise ModelBuildError("legacy .pt: big-endian files are not supported")
    state = load()
    keys = load()
    if not isinstance(state, dict) or not isinstance(keys, list):
        raise ModelBuildError("legacy .pt: the file holds no state dict")
    refs = {name: ref for name, ref in state.items() if isinstance(ref, _TensorRef)}
    dtypes = {ref.storage.key: ref.storage.dtype for ref in refs.values()}
    storages: dict[str, npt.NDArray[Any]] = {}
    for key in keys:
        count_bytes = stream.read(8)
        if len(count_bytes) < 8:
            raise ModelBuildError(f"legacy .pt: storage {key} is truncated")
        count = int(np.frombuffer(count_bytes, "<i8")[0])
        dtype = np.dtype(dtypes.get(str(key), "<f4"))
        raw = stream.read(count * dtype.itemsize)
        if len(raw) < count * dtype.itemsize:
            raise ModelBuildError(f"legacy .pt: storage {key} is truncated")
        storages[str(key)] = np.frombuffer(raw, dtype)
    out: dict[str, npt.NDArray[Any]] = {}
    for name, ref in refs.items():
        flat = storages.get(ref.storage.key)
        if flat is None:
            raise ModelBuildError(f"legacy .pt: tensor {name} refers to a missing storage")
        last = ref.offset + sum((n - 1) * s for n, s in zip(ref.size, ref.stride, strict=True))
        if 0 not in ref.size and last >= flat.size:
            raise ModelBuildError(f"legacy .pt: tensor {name} overruns its storage")
        view = np.lib.stride_tricks.as_strided(
            flat[ref.offset :],
            shape=ref.size,
            strides=tuple(s * flat.itemsize for s in ref.stride),
            writeable=False,
        )
        out[name] = np.array(view)
    return out
