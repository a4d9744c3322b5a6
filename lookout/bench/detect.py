"""`lookout bench detect`: recall of the annotated person and time per frame for detector configurations.

Every `--every`-th visible frame of each single-target sequence is detected; a region-of-interest pass is
centred on the ground-truth box of the previous frame, as a tracker's prediction would be.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from rich.console import Console
from rich.table import Table

from lookout.annotations import read_single
from lookout.bench import table_console
from lookout.cli.config import settings_from_args
from lookout.errors import DataError
from lookout.observations import Box
from lookout.settings import PRECISIONS
from lookout.vision.base import Frame
from lookout.vision.detector import YoloDetector
from lookout.vision.factory import detector_files
from lookout.vision.roi import plan_rois

SEQUENCES = ("otb/Skating1", "otb/Subway", "otb/Crossing", "otb/Human3_f0001-0199", "uav123_10fps/group3_2")
IOU_HIT = 0.5


@dataclass(frozen=True)
class Config:
    """One detector configuration: full-frame input (0: none) and how often it runs; the ROI passes.

    `actors` ROI passes run per frame: one around the annotated person, the others (timing stand-ins for
    further actors) around the mirror images of its box.
    """

    name: str
    full_input: int
    full_every: int = 1
    roi_input: int = 0
    roi_scale: float = 1.5
    roi_threshold: float = 0.1
    actors: int = 1


CONFIGS = (
    Config("full 320", 320),
    Config("full 416", 416),
    Config("full 608", 608),
    Config("full 832", 832),
    Config("full 416 + roi 416 x3 t.25", 416, 1, 416, 3.0, 0.25),
    Config("full 416 + roi 288 x2 t.25", 416, 1, 288, 2.0, 0.25),
    Config("full 416 + roi 224 x1.5 t.25", 416, 1, 224, 1.5, 0.25),
    Config("full 416 + roi 224 x1.5", 416, 1, 224, 1.5),
    Config("full 416 + roi 224 x1.5 t.05", 416, 1, 224, 1.5, 0.05),
    Config("full 416 + roi 256 x2", 416, 1, 256, 2.0),
    Config("full 416 + roi 288 x2", 416, 1, 288, 2.0),
    Config("full 320 + roi 224 x1.5", 320, 1, 224, 1.5),
    Config("roi 224 x1.5 only", 0, 1, 224, 1.5),
    Config("full 416 /3 + roi 224 x1.5", 416, 3, 224, 1.5),
    Config("full 416 /3 + 3 actors roi 224 x1.5", 416, 3, 224, 1.5, actors=3),
    Config("full 320 /3 + 3 actors roi 224 x1.5", 320, 3, 224, 1.5, actors=3),
    Config("full 320 /3 + 3 actors roi 192 x1.5", 320, 3, 192, 1.5, actors=3),
    Config("full 416 + 3 actors roi 224 x1.5", 416, 1, 224, 1.5, actors=3),
)


@dataclass(frozen=True)
class Sample:
    """One benchmark frame: the image, the annotated box, and the previous frame's box (None if hidden)."""

    frame: Frame
    truth: Box
    previous: Box | None


def iou(a: Box, b: Box) -> float:
    """Intersection over union of two (x, y, w, h) boxes."""
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def load_samples(folder: Path, every: int, offset: int = 0) -> list[Sample]:
    """Every `every`-th visible frame of a single-target sequence folder from the `offset`-th, with the
    previous frame's box."""
    single = read_single(folder)
    visible = [i for i, box in enumerate(single.boxes) if box is not None]
    out = []
    for i in visible[offset::every]:
        file, box = single.files[i], single.boxes[i]
        image = cv2.imread(str(file), cv2.IMREAD_COLOR)
        if image is None or box is None:
            raise DataError(f"{file}: unreadable frame")
        out.append(Sample(np.asarray(image, np.uint8), box, single.boxes[i - 1] if i > 0 else box))
    return out


def run_config(detector: YoloDetector, config: Config, samples: Sequence[Sample]) -> dict[str, Any]:
    """Recall at IoU 0.5, other person detections per frame, wall and CPU ms per frame, for one sequence.

    `heights` holds, per frame with a person detection overlapping the annotation (IoU >= 0.1), the
    best-overlapping detection's height over the annotated height.
    """
    hits, others, wall, cpu, heights = 0, 0, [], [], []
    detector.input_size = config.full_input or detector.input_size
    detector.roi_input_size = config.roi_input or detector.roi_input_size
    detector.roi_score_threshold = config.roi_threshold
    for n, s in enumerate(samples):
        size = (s.frame.shape[1], s.frame.shape[0])
        full = config.full_input > 0 and n % config.full_every == 0
        rois = (
            plan_rois(actor_boxes(s.previous, size, config.actors), size, config.roi_scale)
            if (config.roi_input and s.previous)
            else []
        )
        start, start_cpu = time.perf_counter(), time.process_time()
        found = detector.detect(s.frame, rois, full_frame=full) if (full or rois) else []
        wall.append((time.perf_counter() - start) * 1e3)
        cpu.append((time.process_time() - start_cpu) * 1e3)
        scored = [(iou(d.box, s.truth), d.box) for d in found if d.label == "person"]
        people = [v for v, _ in scored]
        best = max(scored, default=None)
        if best is not None and best[0] >= 0.1:
            heights.append(best[1][3] / s.truth[3])
        hits += any(v >= IOU_HIT for v in people)
        others += sum(v < IOU_HIT for v in people)
    n_frames = max(len(samples), 1)
    return {
        "recall": hits / n_frames,
        "others": others / n_frames,
        "wall": wall,
        "cpu": cpu,
        "heights": heights,
    }


def actor_boxes(box: Box | None, size: tuple[int, int], actors: int) -> list[Box]:
    """`box` and, for further actors, its mirror images across the frame's centre lines."""
    if box is None:
        return []
    x, y, w, h = box
    mirrors = [
        (size[0] - x - w, y, w, h),
        (x, size[1] - y - h, w, h),
        (size[0] - x - w, size[1] - y - h, w, h),
    ]
    return [box, *mirrors[: actors - 1]]


def bench(args: argparse.Namespace) -> int:
    """Run every configuration over every sequence and print the table (or JSON)."""
    settings = settings_from_args(args)
    root = Path(args.data) if args.data else settings.data / "tracking"
    if not root.is_dir():
        raise DataError(f"{root}: footage folder not found (set --data or LOOKOUT_DATA)")
    threads = args.threads or settings.vision.threads
    precision = args.precision or settings.vision.precision
    full, roi = detector_files(settings, precision)
    detector = YoloDetector(
        full,
        roi_model_path=roi,
        threads=threads,
        score_threshold=settings.vision.score_threshold,
        spinning=args.spinning,
    )
    configs = [c for c in CONFIGS if not args.configs or c.name in args.configs.split(",")]
    console = Console(stderr=True)
    if not 0 <= args.offset < args.every:
        raise DataError(f"--offset {args.offset}: must be at least 0 and below --every {args.every}")
    samples = {seq: load_samples(root / seq, args.every, args.offset) for seq in SEQUENCES}
    warm = next(iter(samples.values()))[0].frame
    detector.detect(warm, [(0, 0, 64, 64)])
    results: dict[str, Any] = {}
    for config in configs:
        console.log(f"running {config.name}")
        per_seq: dict[str, float] = {}
        others: list[float] = []
        wall: list[float] = []
        cpu: list[float] = []
        heights: list[float] = []
        for seq, seq_samples in samples.items():
            r = run_config(detector, config, seq_samples)
            per_seq[seq.split("/")[-1]] = round(r["recall"], 3)
            others.append(r["others"])
            wall += r["wall"]
            cpu += r["cpu"]
            heights += r["heights"]
        results[config.name] = {
            "recall": per_seq,
            "mean_recall": round(statistics.fmean(per_seq.values()), 3),
            "others_per_frame": round(statistics.fmean(others), 2),
            "height_ratio_median": round(statistics.median(heights), 2) if heights else None,
            "ms_mean": round(statistics.fmean(wall), 2),
            "ms_median": round(statistics.median(wall), 2),
            "cpu_ms_mean": round(statistics.fmean(cpu), 2),
        }
    report = {
        "precision": precision,
        "threads": threads,
        "spinning": args.spinning,
        "every": args.every,
        "offset": args.offset,
        "frames": {k: len(v) for k, v in samples.items()},
        "configs": results,
    }
    if args.json:
        print(json.dumps(report))
    else:
        _print_table(report)
    return 0


def _print_table(report: dict[str, Any]) -> None:
    seqs = [s.split("/")[-1] for s in SEQUENCES]
    table = Table(
        title=f"Detector recall at IoU 0.5, every {report['every']}th visible frame, "
        f"{report['precision']}, {report['threads']} threads"
    )
    table.add_column("configuration")
    for s in seqs:
        table.add_column(s[:10], justify="right")
    for head in ("mean", "others", "h ratio", "ms mean", "ms median", "cpu ms"):
        table.add_column(head, justify="right")
    for name, r in report["configs"].items():
        table.add_row(
            name,
            *(f"{r['recall'][s]:.2f}" for s in seqs),
            f"{r['mean_recall']:.2f}",
            f"{r['others_per_frame']:.2f}",
            "-" if r["height_ratio_median"] is None else f"{r['height_ratio_median']:.2f}",
            f"{r['ms_mean']:.1f}",
            f"{r['ms_median']:.1f}",
            f"{r['cpu_ms_mean']:.1f}",
        )
    table_console().print(table)


def register(subparsers: Any) -> None:
    """Add `lookout bench detect`."""
    parser = subparsers.add_parser("detect", help="detector recall and time per configuration")
    parser.add_argument(
        "--data", default=None, help="tracking footage folder (default: Settings.data/tracking)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--every", type=int, default=5, help="use every N-th visible frame")
    parser.add_argument(
        "--offset", type=int, default=0, help="start at this visible frame (frames apart from --offset 0's)"
    )
    parser.add_argument("--threads", type=int, default=None, help="onnxruntime threads (default: settings)")
    parser.add_argument("--spinning", action="store_true", help="let onnxruntime threads spin")
    parser.add_argument(
        "--precision", choices=PRECISIONS, default=None, help="detector model (default: settings)"
    )
    parser.add_argument("--configs", default=None, help="comma-separated configuration names (default: all)")
    parser.set_defaults(func=bench)
