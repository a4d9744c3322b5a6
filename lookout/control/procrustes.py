"""The simplified weighted Procrustes: only a translation aligns augmented points with required points."""

from __future__ import annotations

from collections.abc import Sequence


def weighted_translation(
    augmented: Sequence[tuple[float, float]],
    required: Sequence[tuple[float, float]],
    weights: Sequence[float],
) -> tuple[float, float] | None:
    """T^c = sum w_i (p^A_i - p^R'_i) / sum w_i; None when every weight is zero (no error, no motion)."""
    if not len(augmented) == len(required) == len(weights):
        raise ValueError(
            f"need one weight and one required point per augmented point, got "
            f"{len(augmented)}, {len(required)}, {len(weights)}"
        )
    total = sum(weights)
    if total <= 0.0:
        return None
    tx = sum(w * (a[0] - r[0]) for a, r, w in zip(augmented, required, weights, strict=True)) / total
    ty = sum(w * (a[1] - r[1]) for a, r, w in zip(augmented, required, weights, strict=True)) / total
    return (tx, ty)


def weighted_mean(points: Sequence[tuple[float, float]], weights: Sequence[float]) -> tuple[float, float]:
    """The weighted mean point (the frame centre when every weight is zero)."""
    total = sum(weights)
    if total <= 0.0:
        return (0.5, 0.5)
    return (
        sum(w * p[0] for p, w in zip(points, weights, strict=True)) / total,
        sum(w * p[1] for p, w in zip(points, weights, strict=True)) / total,
    )
