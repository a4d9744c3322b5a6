"""Aggregate benchmark runs into the JSON of `lookout bench track` and find the worst failure windows."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from lookout.bench.harness import ActorRun
from lookout.bench.metrics import Counts, Outcome, count, long_term_f
from lookout.bench.sequences import Sequence as BenchSequence
from lookout.observations import Box

Truths = dict[tuple[str, str], tuple[Box | None, ...]]
"""(sequence, actor) -> the actor's ground-truth box per frame (None while hidden)."""

WINDOW_GAP = 2
"""Frames of one outcome separated by at most this many other frames form one failure window."""


@dataclass(frozen=True, slots=True)
class Window:
    """A run of failure frames (0-based frame indices into the sequence, inclusive)."""

    sequence: str
    actor: str
    outcome: Outcome
    start: int
    end: int
    frames: int


def summarise(runs: Sequence[ActorRun], truths: Truths) -> dict[str, float]:
    """Ratios over every scored frame of `runs` (pooled over sequences, averaged over seeds)."""
    total = Counts()
    for run in runs:
        total = total + count(run.scores)
    out = total.ratios()
    by_seed: dict[int, list[ActorRun]] = defaultdict(list)
    for run in runs:
        by_seed[run.seed].append(run)
    seeds = sorted(by_seed)
    seed_tp = [_tp_ratio(by_seed[s]) for s in seeds]
    f_scores = [_pooled_f(by_seed[s], truths) for s in seeds]
    t_ms = [t for run in runs for t in run.t_ms]
    out["T_ms"] = float(np.mean(t_ms)) if t_ms else 0.0
    out["F"] = float(np.mean(f_scores)) if f_scores else 0.0
    out["TP_sd"] = float(np.std(seed_tp)) if len(seed_tp) > 1 else 0.0
    out["frames"] = total.frames / max(len(seeds), 1)
    out["runs"] = len(seeds)
    return out


def sequence_counts(runs: Sequence[ActorRun], truths: Truths) -> dict[str, float]:
    """Mean counts per seed over one sequence (all its actors), plus mean D, T and F."""
    summary = summarise(runs, truths)
    seeds = max(int(summary["runs"]), 1)
    total = Counts()
    for run in runs:
        total = total + count(run.scores)
    return {
        "frames": total.frames / seeds,
        "TP": total.tp / seeds,
        "MT": total.mt / seeds,
        "FP": total.fp / seeds,
        "D": summary["D"],
        "T_ms": summary["T_ms"],
        "F": summary["F"],
        "TP_sd": summary["TP_sd"] * total.frames / seeds,
        "runs": summary["runs"],
    }


def truths_of(sequences: Iterable[BenchSequence]) -> Truths:
    """(sequence, actor) -> ground truth per frame."""
    return {(s.name, a): t for s in sequences for a, t in s.actors.items()}


def failure_windows(run: ActorRun, outcome: Outcome = "FP") -> list[Window]:
    """Windows of frames with `outcome`, longest first; frame indices count the enrollment frame as 0."""
    hits = [i + 1 for i, s in enumerate(run.scores) if s.outcome == outcome]
    windows: list[Window] = []
    for i in hits:
        if windows and i - windows[-1].end <= WINDOW_GAP + 1:
            last = windows[-1]
            windows[-1] = Window(last.sequence, last.actor, outcome, last.start, i, last.frames + 1)
        else:
            windows.append(Window(run.sequence, run.actor, outcome, i, i, 1))
    return sorted(windows, key=lambda w: (-w.frames, w.start))


def _tp_ratio(runs: Sequence[ActorRun]) -> float:
    total = Counts()
    for run in runs:
        total = total + count(run.scores)
    return total.tp / max(total.frames, 1)


def _pooled_f(runs: Sequence[ActorRun], truths: Truths) -> float:
    overlaps: list[float] = []
    confidences: list[float | None] = []
    visible: list[bool] = []
    for run in runs:
        truth = truths[(run.sequence, run.actor)]
        overlaps += [s.overlap for s in run.scores]
        confidences += [a.confidence if a is not None else None for a in run.answers]
        visible += [t is not None for t in truth[1:]]
    return long_term_f(overlaps, confidences, visible).f
