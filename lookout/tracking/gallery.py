"""An actor's appearance gallery: a frozen enrollment set plus a managed live bank."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lookout.errors import DataError
from lookout.tracking.config import TrackerConfig

Encodings = npt.NDArray[np.float32]


def _unit_rows(encodings: npt.ArrayLike, what: str) -> Encodings:
    rows = np.atleast_2d(np.asarray(encodings, dtype=np.float32))
    if rows.ndim != 2 or not np.all(np.isfinite(rows)):
        raise DataError(f"{what}: expected finite rows of an appearance encoding, got shape {rows.shape}")
    norms = np.linalg.norm(rows, axis=1, keepdims=True)
    if np.any(norms == 0):
        raise DataError(f"{what}: an appearance encoding is all zeros")
    return np.asarray(rows / norms, dtype=np.float32)


class Gallery:
    """Enrollment encodings and a live bank that adds only distinct encodings.

    The gallery is thinned by uniform random sampling back to L_k when it grows `thin_margin` over L_k
    (paper), the enrollment set left out of it (never dropped) with frozen_enrollment; with history
    "last_l" the live bank is instead a plain window of the last L_k encodings.
    """

    def __init__(self, enrollment: npt.ArrayLike, config: TrackerConfig, rng: np.random.Generator) -> None:
        self._config = config
        self._rng = rng
        self._frozen = _unit_rows(enrollment, "enrollment")
        self.dim = self._frozen.shape[1]
        self._live = np.empty((0, self.dim), dtype=np.float32)
        self._all: Encodings | None = None

    @property
    def encodings(self) -> Encodings:
        """Every stored encoding, enrollment first (rows are unit vectors)."""
        if self._all is None:
            self._all = np.concatenate([self._frozen, self._live]) if len(self._live) else self._frozen
        return self._all

    @property
    def enrollment_size(self) -> int:
        """How many encodings the frozen enrollment set holds."""
        return len(self._frozen)

    @property
    def live_size(self) -> int:
        """How many encodings the live bank holds."""
        return len(self._live)

    def __len__(self) -> int:
        return len(self._frozen) + len(self._live)

    def is_distinct(self, encoding: npt.ArrayLike) -> bool:
        """True when `encoding` is farther than distinct_cost (cosine distance) from every stored one."""
        row = _unit_rows(encoding, "encoding")[0]
        return bool(np.min(1.0 - self.encodings @ row) > self._config.distinct_cost)

    def offer(self, encoding: npt.ArrayLike) -> bool:
        """Add `encoding` to the live bank if the config's rules allow; True when it was added."""
        row = _unit_rows(encoding, "encoding")
        self._check_dim(row)
        cfg = self._config
        if cfg.history == "last_l":
            self._live = np.concatenate([self._live, row])[-cfg.gallery_size :]
            self._all = None
            return True
        if cfg.distinct_encodings and not self.is_distinct(row[0]):
            return False
        self._live = np.concatenate([self._live, row])
        # The paper samples L_k from the whole gallery; frozen_enrollment keeps the enrollment out of it.
        frozen = len(self._frozen) if not cfg.frozen_enrollment else 0
        if frozen + len(self._live) > cfg.gallery_size * (1.0 + cfg.thin_margin):
            size = min(cfg.gallery_size, frozen + len(self._live))
            keep = np.sort(self._rng.choice(frozen + len(self._live), size=size, replace=False))
            if frozen:
                self._frozen = self._frozen[keep[keep < frozen]]
            self._live = self._live[keep[keep >= frozen] - frozen]
        self._all = None
        return True

    def extend_enrollment(self, encoding: npt.ArrayLike) -> bool:
        """Add a distinct `encoding` to the frozen enrollment set (extended enrollment)."""
        row = _unit_rows(encoding, "encoding")
        self._check_dim(row)
        if not self.is_distinct(row[0]):
            return False
        self._frozen = np.concatenate([self._frozen, row])
        self._all = None
        return True

    def _check_dim(self, row: Encodings) -> None:
        if row.shape[1] != self.dim:
            raise DataError(f"encoding has {row.shape[1]} values, the gallery holds {self.dim}")
