"""Recorded perception inputs of a sequence: per frame the detections, their encodings and timings.

Every tracker of a benchmark run consumes the same recording, so all see identical inputs. A
recording is stored as one .npz under Settings.cache/bench, keyed by everything it depends on.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lookout.errors import DataError
from lookout.observations import Box, Detection

FORMAT_VERSION = 1


@dataclass(frozen=True, slots=True)
class FrameInputs:
    """One frame's detections (with encodings in the same order) and what producing them cost."""

    detections: tuple[Detection, ...]
    embeddings: npt.NDArray[np.float32]
    detect_ms: float
    embed_ms: float
    rois: tuple[Box, ...] = ()

    @property
    def embed_ms_per_detection(self) -> float:
        """Embedding time divided over the detections embedded."""
        return self.embed_ms / len(self.detections) if self.detections else 0.0


@dataclass(frozen=True, slots=True)
class Recording:
    """The perception inputs of every frame of one sequence."""

    sequence: str
    frames: tuple[FrameInputs, ...]

    def __len__(self) -> int:
        return len(self.frames)


def cache_key(parts: dict[str, object]) -> str:
    """A stable short hash of everything a recording depends on."""
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cache_path(cache_dir: Path, sequence: str, key: str) -> Path:
    """Where the recording of `sequence` under `key` is stored (the key alone identifies it)."""
    return cache_dir / "bench" / f"{sequence.rsplit('/', 1)[-1]}-{key}.npz"


def save(recording: Recording, path: Path) -> None:
    """Write a recording as one compressed .npz (atomically)."""
    frames = recording.frames
    counts = np.array([len(f.detections) for f in frames], dtype=np.int64)
    labels = sorted({d.label for f in frames for d in f.detections})
    dets = [d for f in frames for d in f.detections]
    dim = next((f.embeddings.shape[1] for f in frames if f.embeddings.ndim == 2 and len(f.detections)), 0)
    embeddings = [f.embeddings for f in frames if len(f.detections)]
    roi_counts = np.array([len(f.rois) for f in frames], dtype=np.int64)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(
        tmp,
        version=np.array(FORMAT_VERSION),
        sequence=np.array(recording.sequence),
        counts=counts,
        boxes=np.array([d.box for d in dets], dtype=np.float64).reshape(-1, 4),
        scores=np.array([d.score for d in dets], dtype=np.float64),
        label_names=np.array(labels, dtype=str),
        labels=np.array([labels.index(d.label) for d in dets], dtype=np.int64),
        embeddings=np.concatenate(embeddings).astype(np.float32)
        if embeddings
        else np.zeros((0, dim), np.float32),
        detect_ms=np.array([f.detect_ms for f in frames], dtype=np.float64),
        embed_ms=np.array([f.embed_ms for f in frames], dtype=np.float64),
        roi_counts=roi_counts,
        rois=np.array([r for f in frames for r in f.rois], dtype=np.float64).reshape(-1, 4),
    )
    tmp.replace(path)


def load(path: Path) -> Recording:
    """Read a recording written by save(); DataError when it is unreadable or of another format."""
    try:
        with np.load(path) as data:
            if int(data["version"]) != FORMAT_VERSION:
                raise DataError(f"{path}: recording format {int(data['version'])}, expected {FORMAT_VERSION}")
            counts = data["counts"]
            boxes, scores, labels = data["boxes"], data["scores"], data["labels"]
            names = [str(n) for n in data["label_names"]]
            embeddings = data["embeddings"]
            detect_ms, embed_ms = data["detect_ms"], data["embed_ms"]
            roi_counts, rois = data["roi_counts"], data["rois"]
            sequence = str(data["sequence"])
    except (OSError, KeyError, ValueError) as exc:
        raise DataError(f"{path}: unreadable recording: {exc}") from exc
    frames: list[FrameInputs] = []
    at = roi_at = 0
    for i, n in enumerate(counts):
        n = int(n)
        dets = tuple(
            Detection(_box(boxes[k]), float(scores[k]), names[int(labels[k])]) for k in range(at, at + n)
        )
        k = int(roi_counts[i])
        frames.append(
            FrameInputs(
                dets,
                embeddings[at : at + n],
                float(detect_ms[i]),
                float(embed_ms[i]),
                tuple(_box(r) for r in rois[roi_at : roi_at + k]),
            )
        )
        at += n
        roi_at += k
    return Recording(sequence, tuple(frames))


def _box(row: Sequence[float] | npt.NDArray[np.float64]) -> Box:
    return (float(row[0]), float(row[1]), float(row[2]), float(row[3]))
