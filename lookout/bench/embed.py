"""`lookout bench embed`: how well each appearance embedder separates the same person from others.

MOT17 mini: ground-truth identities; positives are one person in two frames, negatives two people.
Single-target sequences: the target enrolled in its first frame against the target later (positive) and
against the other people the detector finds in the same frames (negatives); top-1 is the share of frames
where the target is closer to its enrollment than every other person.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from rich.console import Console
from rich.table import Table

from lookout.annotations import MOT_PEDESTRIAN, read_mot_gt
from lookout.bench import lookalike, table_console
from lookout.bench.detect import SEQUENCES, Sample, iou, load_samples
from lookout.bench.metrics import auc, d_prime
from lookout.cli.config import settings_from_args
from lookout.errors import DataError
from lookout.observations import Box
from lookout.settings import Settings
from lookout.vision.base import Embedder
from lookout.vision.build import model_file
from lookout.vision.detector import YoloDetector
from lookout.vision.embedders import CnnEmbedder, FusedEmbedder, HistogramEmbedder
from lookout.vision.factory import DETECTOR_MODEL, EMBEDDER_MODEL

MIN_VISIBILITY = 0.5
OTHER_MAX_IOU = 0.3
"""A detection overlapping the target less than this counts as another person."""


def mot_pairs(embedder: Embedder, folder: Path) -> tuple[list[float], list[float], list[bool], float]:
    """Positive and negative cosines, top-1 matches of later frames to the first, and ms per box."""
    by_frame: dict[int, list[tuple[int, Box]]] = defaultdict(list)
    for row in read_mot_gt(folder / "gt" / "gt.txt"):
        if row.considered and row.label == MOT_PEDESTRIAN and row.visibility >= MIN_VISIBILITY:
            by_frame[row.frame].append((row.identity, row.box))
    ids, rows, elapsed, count = [], [], 0.0, 0
    for frame_no in sorted(by_frame):
        image = cv2.imread(str(folder / "img1" / f"{frame_no:06d}.jpg"), cv2.IMREAD_COLOR)
        if image is None:
            raise DataError(f"{folder}: frame {frame_no} unreadable")
        start = time.perf_counter()
        rows.append(embedder.embed(np.asarray(image, np.uint8), [b for _, b in by_frame[frame_no]]))
        elapsed += time.perf_counter() - start
        count += len(by_frame[frame_no])
        ids.append(np.array([i for i, _ in by_frame[frame_no]]))
    pos, neg, top1 = [], [], []
    for a in range(len(rows)):
        for b in range(a + 1, len(rows)):
            sim = rows[a] @ rows[b].T
            same = ids[a][:, None] == ids[b][None, :]
            pos += sim[same].tolist()
            neg += sim[~same].tolist()
    first_ids, first = ids[0], rows[0]
    for later_ids, later in zip(ids[1:], rows[1:], strict=True):
        sim = later @ first.T
        for k, person in enumerate(later_ids):
            if person in first_ids:
                top1.append(bool(first_ids[int(np.argmax(sim[k]))] == person))
    return pos, neg, top1, elapsed * 1e3 / max(count, 1)


def single_target_pairs(
    embedder: Embedder, samples: Sequence[Sample], others: Sequence[list[Box]]
) -> tuple[list[float], list[float], list[bool]]:
    """Target-to-enrollment cosines, other-people-to-enrollment cosines, and per-frame top-1 matches."""
    enrolled = embedder.embed(samples[0].frame, [samples[0].truth])[0]
    pos, neg, top1 = [], [], []
    for sample, other in zip(samples[1:], others[1:], strict=True):
        sims = embedder.embed(sample.frame, [sample.truth, *other]) @ enrolled
        pos.append(float(sims[0]))
        neg += sims[1:].tolist()
        if len(other):
            top1.append(bool(sims[0] > sims[1:].max()))
    return pos, neg, top1


def other_people(detector: YoloDetector, samples: Sequence[Sample]) -> list[list[Box]]:
    """Person detections in each sample that are not the target."""
    out = []
    for s in samples:
        found = detector.detect(s.frame)
        out.append([d.box for d in found if d.label == "person" and iou(d.box, s.truth) < OTHER_MAX_IOU])
    return out


def embedders(settings: Settings) -> dict[str, Embedder]:
    """The embedders compared: histogram, CNN at two crop sizes, and fusions."""
    path = model_file(settings, EMBEDDER_MODEL)
    threads = settings.vision.threads
    hist = HistogramEmbedder()
    cnn = CnnEmbedder(path, (128, 64), threads)
    return {
        "histogram": hist,
        "cnn 128x64": cnn,
        "cnn 224x224": CnnEmbedder(path, (224, 224), threads),
        "fused 0.5/0.5": FusedEmbedder([hist, cnn], [0.5, 0.5]),
        "fused 0.7/0.3": FusedEmbedder([hist, cnn], [0.7, 0.3]),
        "fused 0.3/0.7": FusedEmbedder([hist, cnn], [0.3, 0.7]),
    }


def bench(args: argparse.Namespace) -> int:
    """Measure every embedder on MOT17 mini and the single-target sequences; print a table or JSON."""
    settings = settings_from_args(args)
    root = Path(args.data) if args.data else settings.data / "tracking"
    if not root.is_dir():
        raise DataError(f"{root}: footage folder not found (set --data or LOOKOUT_DATA)")
    if args.lookalikes:
        return lookalike.bench(settings, root, args.json)
    console = Console(stderr=True)
    detector = YoloDetector(
        model_file(settings, DETECTOR_MODEL), input_size=608, threads=settings.vision.threads
    )
    console.log("loading single-target frames and detecting the other people")
    singles = {seq: load_samples(root / seq, args.every) for seq in SEQUENCES}
    others = {seq: other_people(detector, s) for seq, s in singles.items()}
    mots = sorted(p for p in (root / "mot17_mini").iterdir() if (p / "gt").is_dir())
    results: dict[str, Any] = {}
    for name, embedder in embedders(settings).items():
        console.log(f"measuring {name}")
        mot_pos: list[float] = []
        mot_neg: list[float] = []
        mot_top1: list[bool] = []
        ms: list[float] = []
        for folder in mots:
            p, n, t, per_box = mot_pairs(embedder, folder)
            mot_pos, mot_neg, mot_top1 = mot_pos + p, mot_neg + n, mot_top1 + t
            ms.append(per_box)
        st_auc, st_top1 = {}, []
        for seq, samples in singles.items():
            p, n, t = single_target_pairs(embedder, samples, others[seq])
            st_auc[seq.split("/")[-1]] = round(auc(p, n), 3)
            st_top1 += t
        results[name] = {
            "mot_auc": round(auc(mot_pos, mot_neg), 3),
            "mot_d_prime": round(d_prime(mot_pos, mot_neg), 2),
            "mot_top1": round(float(np.mean(mot_top1)), 3),
            "single_auc": st_auc,
            "single_auc_mean": round(statistics.fmean(st_auc.values()), 3),
            "single_top1": round(float(np.mean(st_top1)), 3),
            "ms_per_box": round(statistics.fmean(ms), 2),
        }
    if args.json:
        print(json.dumps({"every": args.every, "embedders": results}))
    else:
        _print_table(results)
    return 0


def _print_table(results: dict[str, Any]) -> None:
    table = Table(title="Appearance embedders: same vs different person")
    for head in ("embedder", "MOT AUC", "MOT d'", "MOT top-1", "single AUC", "single top-1", "ms/box"):
        table.add_column(head, justify="left" if head == "embedder" else "right")
    for name, r in results.items():
        table.add_row(
            name,
            f"{r['mot_auc']:.3f}",
            f"{r['mot_d_prime']:.2f}",
            f"{r['mot_top1']:.3f}",
            f"{r['single_auc_mean']:.3f}",
            f"{r['single_top1']:.3f}",
            f"{r['ms_per_box']:.2f}",
        )
    table_console().print(table)


def register(subparsers: Any) -> None:
    """Add `lookout bench embed`."""
    parser = subparsers.add_parser(
        "embed", help="appearance embedders: separation of same and different people"
    )
    parser.add_argument(
        "--data", default=None, help="tracking footage folder (default: Settings.data/tracking)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--every", type=int, default=10, help="use every N-th visible single-target frame")
    parser.add_argument(
        "--lookalikes",
        action="store_true",
        help="instead: target vs the other people of the same take, on the bench track recordings",
    )
    parser.set_defaults(func=bench)
