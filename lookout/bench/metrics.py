"""Tracker metrics of the paper (supplementary "Tracking Evaluation") and the VOT long-term F-score.

Per frame and per enrolled actor, with IoU 0.5 against the ground truth: TP when the tracker gives the
right box or correctly gives none while the actor is hidden; FP when it gives a wrong box (visible or
not); MT when it gives none while the actor is visible. D is the distance between the ground-truth
centre and the tracker's box centre, where the frame centre stands in for whichever of the two is
missing (no box given, or the actor hidden): a correct "none" while hidden scores D = 0, a box given
while hidden scores its distance from the frame centre.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lookout.observations import Box

IOU_THRESHOLD = 0.5
VOT_THRESHOLDS = 100
"""At most this many confidence thresholds, drawn from the confidence distribution (VOT-LT toolkit)."""

Outcome = Literal["TP", "FP", "MT"]


def iou(a: Box, b: Box) -> float:
    """Intersection over union of two (x, y, w, h) boxes; 0 when either has no area."""
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    if aw <= 0 or ah <= 0 or bw <= 0 or bh <= 0:
        return 0.0
    iw = min(ax + aw, bx + bw) - max(ax, bx)
    ih = min(ay + ah, by + bh) - max(ay, by)
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    return inter / (aw * ah + bw * bh - inter)


def auc(pos: Sequence[float], neg: Sequence[float]) -> float:
    """Probability that a random positive scores above a random negative (ties count half)."""
    p, n = np.asarray(pos)[:, None], np.asarray(neg)[None, :]
    if not p.size or not n.size:
        return float("nan")
    return float(np.mean((p > n) + 0.5 * (p == n)))


def d_prime(pos: Sequence[float], neg: Sequence[float]) -> float:
    """Separation of the two score distributions in pooled standard deviations."""
    spread = np.sqrt((np.var(pos) + np.var(neg)) / 2.0)
    return float((np.mean(pos) - np.mean(neg)) / spread) if spread > 0 else float("inf")


def centre(box: Box) -> tuple[float, float]:
    """The centre of an (x, y, w, h) box."""
    return (box[0] + box[2] / 2.0, box[1] + box[3] / 2.0)


@dataclass(frozen=True, slots=True)
class FrameScore:
    """The outcome of one scored frame, the distance D (pixels) and the IoU with the ground truth."""

    outcome: Outcome
    distance: float
    overlap: float


def score_frame(answer: Box | None, truth: Box | None, frame_size: tuple[int, int]) -> FrameScore:
    """Score one frame: `answer` is the tracker's box (None: no box), `truth` None while hidden."""
    frame_centre = (frame_size[0] / 2.0, frame_size[1] / 2.0)
    a = centre(answer) if answer is not None else frame_centre
    t = centre(truth) if truth is not None else frame_centre
    distance = math.hypot(a[0] - t[0], a[1] - t[1])
    if truth is None:
        return FrameScore("TP" if answer is None else "FP", distance, 0.0)
    if answer is None:
        return FrameScore("MT", distance, 0.0)
    overlap = iou(answer, truth)
    return FrameScore("TP" if overlap >= IOU_THRESHOLD else "FP", distance, overlap)


@dataclass(frozen=True, slots=True)
class Counts:
    """Frame counts of one tracker over one or more sequences; `d_sum` is the sum of D (pixels)."""

    frames: int = 0
    tp: int = 0
    fp: int = 0
    mt: int = 0
    d_sum: float = 0.0

    def __add__(self, other: Counts) -> Counts:
        return Counts(
            self.frames + other.frames,
            self.tp + other.tp,
            self.fp + other.fp,
            self.mt + other.mt,
            self.d_sum + other.d_sum,
        )

    def ratios(self) -> dict[str, float]:
        """TP, MT, FP as fractions of the scored frames and the mean D in pixels."""
        n = max(self.frames, 1)
        return {"TP": self.tp / n, "MT": self.mt / n, "FP": self.fp / n, "D": self.d_sum / n}


def count(scores: Iterable[FrameScore]) -> Counts:
    """Sum the outcomes of scored frames."""
    frames = tp = fp = mt = 0
    d_sum = 0.0
    for s in scores:
        frames += 1
        d_sum += s.distance
        if s.outcome == "TP":
            tp += 1
        elif s.outcome == "FP":
            fp += 1
        else:
            mt += 1
    return Counts(frames, tp, fp, mt, d_sum)


@dataclass(frozen=True, slots=True)
class LongTermScore:
    """VOT long-term precision, recall and F at the confidence threshold that maximises F."""

    precision: float
    recall: float
    f: float
    threshold: float


def long_term_f(
    overlaps: Sequence[float], confidences: Sequence[float | None], visible: Sequence[bool]
) -> LongTermScore:
    """VOT-LT F: per frame the IoU with the truth (0 while hidden) and the confidence (None: no box).

    Pr(tau) is the mean IoU over frames reported with confidence >= tau, Re(tau) the sum of those IoUs
    over the number of visible frames; F = 2 Pr Re / (Pr + Re), maximised over tau.
    """
    if not (len(overlaps) == len(confidences) == len(visible)):
        raise ValueError("overlaps, confidences and visible must have one entry per frame")
    given = np.array([c is not None for c in confidences], dtype=bool)
    conf = np.array([c if c is not None else -np.inf for c in confidences], dtype=np.float64)
    ov = np.asarray(overlaps, dtype=np.float64)
    n_visible = int(np.count_nonzero(visible))
    if not given.any() or n_visible == 0:
        return LongTermScore(0.0, 0.0, 0.0, math.inf)
    reported = np.unique(conf[given])
    if len(reported) > VOT_THRESHOLDS:
        reported = np.unique(np.quantile(reported, np.linspace(0.0, 1.0, VOT_THRESHOLDS)))
    best = LongTermScore(0.0, 0.0, 0.0, float(reported[-1]))
    for tau in reported[::-1]:
        kept = given & (conf >= tau)
        k = int(np.count_nonzero(kept))
        if k == 0:
            continue
        precision = float(ov[kept].sum() / k)
        recall = float(ov[kept].sum() / n_visible)
        f = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
        if f > best.f:
            best = LongTermScore(precision, recall, f, float(tau))
    return best
