"""`lookout bench embed --lookalikes`: telling a take's target from the other people in the same take.

On the recordings of `lookout bench track` (the detections and fused encodings every tracker sees), per
single-target take: positives are detections of the target (IoU >= 0.5 with its box), negatives the other
person detections of the same frames (IoU < 0.05), the look-alikes an identity switch goes to. The first
TRAIN_FRACTION of the take is what a tracker has seen (the target's gallery and the people beside it);
later detections are scored by three rules, each as an AUC (1: every target scored above every other):
the lowest distance to the target's early encodings (an absolute gate, as the paper's), that distance
over the lowest distance to the others' early encodings (the contrast ratio), and a per-take
class-balanced ridge discriminant fitted on the early encodings (a learned look, "learn within the take").
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from rich.console import Console
from rich.table import Table

from lookout.bench import table_console
from lookout.bench.cache import Recording
from lookout.bench.metrics import auc, iou
from lookout.bench.record import load_or_record
from lookout.bench.sequences import Sequence as BenchSequence
from lookout.bench.sequences import load_all
from lookout.settings import Settings

TRAIN_FRACTION = 0.3
RIDGE = 0.01
Rows = npt.NDArray[np.float64]


def take_pairs(
    sequence: BenchSequence, recording: Recording
) -> tuple[list[tuple[int, Rows]], list[tuple[int, Rows]]]:
    """(frame, encoding) of the target's detections and of the other people's, over the whole take."""
    truth = next(iter(sequence.actors.values()))
    targets: list[tuple[int, Rows]] = []
    others: list[tuple[int, Rows]] = []
    for i, (inputs, box) in enumerate(zip(recording.frames, truth, strict=True)):
        for detection, row in zip(inputs.detections, inputs.embeddings, strict=True):
            if detection.label != "person":
                continue
            overlap = iou(detection.box, box) if box is not None else 0.0
            if overlap >= 0.5:
                targets.append((i, np.asarray(row, np.float64)))
            elif overlap < 0.05:
                others.append((i, np.asarray(row, np.float64)))
    return targets, others


def ridge_weights(positives: Rows, negatives: Rows, ridge: float = RIDGE) -> Rows:
    """Class-balanced ridge regression of +1 on positives, -1 on negatives (dual form); last weight bias."""
    x = np.vstack([positives, negatives])
    x = np.hstack([x, np.ones((len(x), 1))])
    y = np.concatenate([np.ones(len(positives)), -np.ones(len(negatives))])
    w = np.concatenate(
        [np.full(len(positives), 0.5 / len(positives)), np.full(len(negatives), 0.5 / len(negatives))]
    )
    alpha = np.linalg.solve(w[:, None] * (x @ x.T) + ridge * np.eye(len(x)), w * y)
    return np.asarray(x.T @ alpha)


def measure(
    targets: Sequence[tuple[int, Rows]], others: Sequence[tuple[int, Rows]], frames: int
) -> dict[str, Any]:
    """AUCs of the three rules on the later part of a take (None where a part has too few people)."""
    cut = int(frames * TRAIN_FRACTION)
    early_t = np.array([r for i, r in targets if i < cut])
    early_o = np.array([r for i, r in others if i < cut])
    late_t = np.array([r for i, r in targets if i >= cut])
    late_o = np.array([r for i, r in others if i >= cut])
    counts = {"targets": len(late_t), "others": len(late_o)}
    if min(len(early_t), len(early_o)) < 2 or min(len(late_t), len(late_o)) < 1:
        return {**counts, "absolute": None, "contrast": None, "ridge": None}

    def lowest(bank: Rows, rows: Rows) -> Rows:
        return np.asarray((1.0 - bank @ rows.T).min(axis=0))

    def ratio(rows: Rows) -> Rows:
        return lowest(early_t, rows) / np.maximum(lowest(early_o, rows), 1e-6)

    w = ridge_weights(early_t, early_o)
    return {
        **counts,
        "absolute": round(auc((-lowest(early_t, late_t)).tolist(), (-lowest(early_t, late_o)).tolist()), 3),
        "contrast": round(auc((-ratio(late_t)).tolist(), (-ratio(late_o)).tolist()), 3),
        "ridge": round(auc((late_t @ w[:-1]).tolist(), (late_o @ w[:-1]).tolist()), 3),
    }


def bench(settings: Settings, root: Path, as_json: bool) -> int:
    """Measure the three rules on every single-target take under `root`, from its bench recording."""
    from lookout.bench.track import load_perception

    console = Console(stderr=True)
    identity, perception = load_perception(settings)
    results: dict[str, Any] = {}
    for sequence in (s for s in load_all(root) if s.kind == "single"):
        console.log(f"{sequence.name}: loading (or recording) its bench track inputs")
        recording, _ = load_or_record(
            sequence, perception, identity, settings.cache, "lookout", embedder=settings.vision.embedder
        )
        targets, others = take_pairs(sequence, recording)
        results[sequence.name] = measure(targets, others, len(recording))
    if as_json:
        print(
            json.dumps(
                {"train_fraction": TRAIN_FRACTION, "embedder": settings.vision.embedder, "takes": results}
            )
        )
        return 0
    table = Table(
        title=f"Target vs the other people of the same take ({settings.vision.embedder} encodings), AUC"
    )
    for head in ("take", "targets", "others", "absolute", "contrast", "ridge"):
        table.add_column(head, justify="left" if head == "take" else "right")
    for name, r in results.items():
        cells = [f"{r[k]:.3f}" if r[k] is not None else "-" for k in ("absolute", "contrast", "ridge")]
        table.add_row(name, str(r["targets"]), str(r["others"]), *cells)
    table_console().print(table)
    return 0
