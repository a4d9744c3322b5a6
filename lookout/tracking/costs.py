"""Association costs: IoU, appearance (lowest and average of the N lowest), the dynamic cost and gates."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import linear_sum_assignment

from lookout.tracking.config import TrackerConfig

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

INCOMPATIBLE = 1e6
"""The cost given to a gated pair; the assignment drops any pair left at this cost."""


def iou_matrix(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """IoU of every box in `a` (n x 4, x y w h) with every box in `b` (m x 4)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    ax1, ay1 = a[:, 0:1], a[:, 1:2]
    ax2, ay2 = ax1 + a[:, 2:3], ay1 + a[:, 3:4]
    bx1, by1 = b[:, 0], b[:, 1]
    bx2, by2 = bx1 + b[:, 2], by1 + b[:, 3]
    iw = np.clip(np.minimum(ax2, bx2) - np.maximum(ax1, bx1), 0.0, None)
    ih = np.clip(np.minimum(ay2, by2) - np.maximum(ay1, by1), 0.0, None)
    inter = iw * ih
    union = (a[:, 2:3] * a[:, 3:4]) + (b[:, 2] * b[:, 3]) - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def appearance_costs(
    gallery: npt.NDArray[np.floating], queries: npt.NDArray[np.floating], n_lowest: int
) -> tuple[FloatArray, FloatArray]:
    """(lowest, average of the `n_lowest` lowest) cosine distances of each query row to a gallery.

    Rows of both are unit vectors; with an empty gallery every cost is 2 (the largest distance).
    """
    m = queries.shape[0]
    if gallery.shape[0] == 0 or m == 0:
        full = np.full(m, 2.0)
        return full, full.copy()
    dist = 1.0 - (gallery.astype(np.float64) @ queries.astype(np.float64).T)  # L x m
    k = min(n_lowest, dist.shape[0])
    lowest = np.partition(dist, k - 1, axis=0)[:k] if k < dist.shape[0] else dist
    return lowest.min(axis=0), lowest.mean(axis=0)


def crowded(iou_cost: FloatArray, tau_overlap: float) -> BoolArray:
    """Per track: True when two or more detections compete for it spatially (IoU cost < tau_overlap)."""
    return np.asarray((iou_cost < tau_overlap).sum(axis=1) >= 2, dtype=np.bool_)


@dataclass(frozen=True, slots=True)
class CostInputs:
    """What the dynamic cost needs for n tracks and m detections."""

    iou_cost: FloatArray
    """n x m, 1 - IoU with the track's last box (ignored for lost and recovering tracks)."""
    min_cost: FloatArray
    """n x m, lowest cosine distance to the track's gallery (only read where appearance is used)."""
    avg_cost: FloatArray
    """n x m, average of the N lowest cosine distances."""
    tracked: BoolArray
    """n, True for a track in normal tracking (not lost, not recovering)."""
    recovering: BoolArray
    """n, True for a track in recovery."""
    allowed: BoolArray
    """n x m, False where the pair can never match (for example a label other than the actor's kind)."""
    loose: BoolArray
    """n, True for a track that may use the loose recovery gates (lost long enough)."""


def uses_appearance(iou_cost: FloatArray, tracked: BoolArray, config: TrackerConfig) -> BoolArray:
    """Per track: whether its costs need appearance (crowded, lost or recovering)."""
    return np.asarray(crowded(iou_cost, config.tau_overlap) | ~tracked, dtype=np.bool_)


def isolated_gate_on(config: TrackerConfig) -> bool:
    """Whether uncrowded tracked actors are gated on appearance too (not the paper's default)."""
    return config.isolated_max_avg_appearance_cost < 2.0


def needs_costs(iou_cost: FloatArray, tracked: BoolArray, config: TrackerConfig) -> BoolArray:
    """Per track: whether its appearance costs must be computed (used in the cost or in a gate)."""
    if isolated_gate_on(config):
        return np.ones(len(tracked), dtype=np.bool_)
    return uses_appearance(iou_cost, tracked, config)


def dynamic_cost(inputs: CostInputs, config: TrackerConfig) -> FloatArray:
    """The n x m cost matrix of the pseudo-code, gated pairs at INCOMPATIBLE.

    Tracked and uncrowded: IoU cost only. Tracked and crowded: IoU + lowest + average appearance.
    Lost or recovering: lowest + average appearance only (no motion gating; with recovery_continuity
    a recovering track stays within the IoU gate of its last candidate). Gates: IoU cost above
    max_iou_cost (tracked tracks), lowest appearance above max_min_appearance_cost or average above
    max_avg_appearance_cost (wherever appearance is used); optionally, the average above
    isolated_max_avg_appearance_cost for uncrowded tracked tracks.
    """
    iou_cost, tracked = inputs.iou_cost, inputs.tracked
    appearance = uses_appearance(iou_cost, tracked, config)[:, None]
    track_rows = tracked[:, None]
    feature = inputs.min_cost + inputs.avg_cost
    cost = np.where(track_rows, iou_cost, 0.0) + np.where(appearance, feature, 0.0)
    gated = ~inputs.allowed
    gated |= track_rows & (iou_cost > config.max_iou_cost)
    gated |= appearance & ~looks_alike(inputs, config)
    if config.recovery_continuity:
        gated |= inputs.recovering[:, None] & (iou_cost > config.max_iou_cost)
    if isolated_gate_on(config):
        gated |= track_rows & ~appearance & (inputs.avg_cost > config.isolated_max_avg_appearance_cost)
    return np.where(gated, INCOMPATIBLE, cost)


def within_gates(
    min_cost: FloatArray, avg_cost: FloatArray, config: TrackerConfig, margin: float = 0.0
) -> BoolArray:
    """Where both appearance costs are within the gates (widened by `margin`)."""
    return np.asarray(
        (min_cost <= config.max_min_appearance_cost + margin)
        & (avg_cost <= config.max_avg_appearance_cost + margin),
        dtype=np.bool_,
    )


def looks_alike(inputs: CostInputs, config: TrackerConfig) -> BoolArray:
    """n x m: within the appearance gates; for a lost or recovering track, within the loose gates when
    the detection is the only one there (a look-alike beside it keeps the strict gates)."""
    strict = within_gates(inputs.min_cost, inputs.avg_cost, config)
    if config.loose_recovery_margin <= 0:
        return strict
    loose = within_gates(inputs.min_cost, inputs.avg_cost, config, config.loose_recovery_margin)
    loose &= inputs.allowed
    alone = (inputs.loose & (loose.sum(axis=1) == 1))[:, None]
    return np.asarray(strict | (alone & loose), dtype=np.bool_)


def needs_embedding(
    iou_cost: FloatArray, tracked: BoolArray, allowed: BoolArray, config: TrackerConfig
) -> BoolArray:
    """Per detection: whether any track's association needs its appearance encoding."""
    appearance = needs_costs(iou_cost, tracked, config)[:, None]
    reachable = allowed & (~tracked[:, None] | (iou_cost <= config.max_iou_cost))
    return np.asarray((appearance & reachable).any(axis=0), dtype=np.bool_)


def assign(cost: FloatArray) -> list[tuple[int, int]]:
    """Globally optimal (track, detection) pairs by the Hungarian method, gated pairs dropped."""
    if cost.size == 0:
        return []
    rows, cols = linear_sum_assignment(cost)
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if cost[i, j] < INCOMPATIBLE]


def assignment_margins(cost: FloatArray, pairs: Sequence[tuple[int, int]]) -> dict[int, float]:
    """Per assigned track: how much more its next-best compatible detection would cost than the one it
    got (inf when no other detection is compatible with it)."""
    out: dict[int, float] = {}
    for i, j in pairs:
        row = np.delete(cost[i], j)
        others = row[row < INCOMPATIBLE]
        out[i] = float(others.min() - cost[i, j]) if others.size else float("inf")
    return out


def assign_in_stages(
    cost_for: Callable[[BoolArray], FloatArray], stages: Sequence[BoolArray], columns: int
) -> list[tuple[int, int]]:
    """Hungarian assignment of each stage's rows (n-long masks, in order) to the columns left by earlier
    stages, gated pairs dropped; `cost_for(free)` gives the n x `columns` costs once only the `free`
    columns are left (a detection an earlier stage took is no longer there to compete)."""
    pairs: list[tuple[int, int]] = []
    free = np.ones(columns, dtype=np.bool_)
    for rows in stages:
        cost = cost_for(free.copy())
        r, c = np.flatnonzero(rows), np.flatnonzero(free)
        for i, j in assign(cost[np.ix_(r, c)]):
            pairs.append((int(r[i]), int(c[j])))
            free[c[j]] = False
    return pairs
