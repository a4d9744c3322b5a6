"""The encodings one tracker update asks for, from an array of them or an embedder called lazily."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from lookout.errors import DataError

EmbedFn = Callable[[Sequence[int]], npt.NDArray[np.float32]]
"""Lazy embeddings: given detection indices, one unit row per index, in that order."""

EmbeddingSource = npt.NDArray[np.float32] | EmbedFn
"""Either every detection's encoding (m x dim) or a function that computes the ones asked for."""


class LazyEmbeddings:
    """Caches the encodings fetched from an EmbeddingSource, so each detection is embedded once."""

    def __init__(self, source: EmbeddingSource, count: int) -> None:
        self._source = source
        self._count = count
        self._rows: dict[int, npt.NDArray[np.float32]] = {}

    def get(self, indices: Sequence[int]) -> npt.NDArray[np.float32]:
        """One row per index, in order; each detection is embedded at most once."""
        missing = list(dict.fromkeys(j for j in indices if j not in self._rows))
        if missing:
            if callable(self._source):
                rows = np.asarray(self._source(missing), dtype=np.float32)
            else:
                if self._source.shape[0] != self._count:
                    raise DataError(f"{self._source.shape[0]} embeddings for {self._count} detections")
                rows = np.asarray(self._source[missing], dtype=np.float32)
            if rows.ndim != 2 or rows.shape[0] != len(missing):
                raise DataError(f"embedder returned shape {rows.shape} for {len(missing)} boxes")
            self._rows.update(zip(missing, rows, strict=True))
        return np.stack([self._rows[j] for j in indices]) if indices else np.empty((0, 0), np.float32)

    @property
    def computed(self) -> int:
        """How many detections have been embedded so far."""
        return len(self._rows)
