"""Test helpers for the tracker on real footage: cached detector/embedder calls and per-frame scoring."""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lookout.observations import ActorObservation, Box, Detection
from lookout.tracking.costs import iou_matrix
from lookout.tracking.pipeline import embedder_kind


def _frame_key(frame: np.ndarray) -> str:
    return hashlib.blake2b(np.ascontiguousarray(frame[::7, ::7]).tobytes(), digest_size=12).hexdigest()


def _round(boxes: Sequence[Box]) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(round(float(v), 1) for v in b) for b in boxes)


class DiskCache:
    """A pickled dict under a cache folder, saved on demand."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.data: dict[Any, Any] = {}
        if path.is_file():
            with path.open("rb") as f:
                self.data = pickle.load(f)
        self.dirty = False

    def save(self) -> None:
        if self.dirty:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_suffix(".tmp")
            with tmp.open("wb") as f:
                pickle.dump(self.data, f)
            tmp.replace(self.path)
            self.dirty = False


class CachedDetector:
    """Wraps a ROI detector; identical calls (frame, regions, full flag) are answered from disk."""

    def __init__(self, inner: Any, cache: DiskCache) -> None:
        self.inner = inner
        self.cache = cache

    def detect(self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        key = ("det", _frame_key(frame), _round(rois), full_frame)
        if key not in self.cache.data:
            self.cache.data[key] = self.inner.detect(frame, rois, full_frame=full_frame)
            self.cache.dirty = True
        return list(self.cache.data[key])


class CachedEmbedder:
    """Wraps an embedder; encodings of a (frame, box) already computed are answered from disk."""

    def __init__(self, inner: Any, cache: DiskCache) -> None:
        self.inner = inner
        self.dim = inner.dim
        self.kind = embedder_kind(inner)
        self.cache = cache

    def embed(self, frame: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
        fk = _frame_key(frame)
        keys = [("emb", self.kind, self.dim, fk, b) for b in _round(boxes)]
        missing = [i for i, k in enumerate(keys) if k not in self.cache.data]
        if missing:
            rows = self.inner.embed(frame, [boxes[i] for i in missing])
            for i, row in zip(missing, rows, strict=True):
                self.cache.data[keys[i]] = np.asarray(row, np.float32)
            self.cache.dirty = True
        return np.stack([self.cache.data[k] for k in keys]) if keys else np.zeros((0, self.dim), np.float32)


@dataclass
class Score:
    """The paper's per-frame counts for one actor (product.md): TP, FP, MT over annotated frames."""

    tp: int = 0
    fp: int = 0
    mt: int = 0
    visible: int = 0
    found: int = 0
    """Visible frames with the right box (for recall)."""

    def add(self, obs: ActorObservation, truth: Box | None) -> None:
        given = obs.box if obs.visible else None
        if truth is not None:
            self.visible += 1
        if given is None:
            if truth is None:
                self.tp += 1
            else:
                self.mt += 1
        elif truth is not None and iou_matrix([given], [truth])[0, 0] >= 0.5:
            self.tp += 1
            self.found += 1
        else:
            self.fp += 1

    @property
    def recall(self) -> float:
        return self.found / self.visible if self.visible else 1.0
