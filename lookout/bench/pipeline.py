"""`lookout bench pipeline`: per-stage latency and full-pipeline throughput of detection + tracking."""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import time
from collections import Counter
from collections.abc import AsyncIterator, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lookout.bench.floor import PASSES, Floor
from lookout.bench.metrics import score_frame
from lookout.cli.config import settings_from_args
from lookout.errors import DataError
from lookout.observations import Box, Detection
from lookout.settings import PRECISIONS
from lookout.tracking.async_pipeline import AsyncTrackingPipeline
from lookout.tracking.config import VARIANTS, TrackerConfig, appearance_gates
from lookout.tracking.costs import iou_matrix
from lookout.tracking.footage import Footage
from lookout.tracking.pipeline import DetectionPlan, RoiDetector, StageTimes, TrackingPipeline, frame_size
from lookout.tracking.tracker import Tracker
from lookout.vision.base import Embedder, Frame
from lookout.vision.roi import PassBudget, full_frame_pixels

BENCH_SIZE = (640, 360)
SPEED_SEQUENCE = "otb/Skating1"
RECALL_SEQUENCES = (
    "otb/Skating1",
    "otb/Subway",
    "otb/Crossing",
    "otb/Human3_f0001-0199",
    "uav123_10fps/group3_2",
)


def _resized(frames: Sequence[Frame], size: tuple[int, int]) -> tuple[list[Frame], float, float]:
    h, w = frames[0].shape[:2]
    sx, sy = size[0] / w, size[1] / h
    if (w, h) == size:
        return list(frames), 1.0, 1.0
    return [np.asarray(cv2.resize(f, size, interpolation=cv2.INTER_AREA), np.uint8) for f in frames], sx, sy


def _enroll_actors(pipe: TrackingPipeline, frame: Frame, first: Box, actors: int) -> None:
    """The annotated person plus the largest other people of the first frame, up to `actors`."""
    pipe.enroll(frame, "actor1", box=first, t=0.0)
    others = [d for d in pipe.detector.detect(frame) if d.label == "person"]
    others = [d for d in others if iou_matrix([first], [d.box])[0, 0] < 0.1]
    others.sort(key=lambda d: -d.box[2] * d.box[3])
    for k, det in enumerate(others[: actors - 1], start=2):
        pipe.enroll(frame, f"actor{k}", box=det.box, t=0.0)


def _pipeline(args: argparse.Namespace, detector: RoiDetector, embedder: Embedder) -> TrackingPipeline:
    overrides = {"seed": args.seed, "roi_scale": args.roi_scale, **appearance_gates(args.embedder)}
    config = TrackerConfig.ablated(args.variant, **{**overrides, **dict(args.set)})
    tracker = Tracker(config)
    return TrackingPipeline(
        detector,
        embedder,
        tracker,
        use_rois=not args.no_rois,
        full_frame_every=args.full_frame_every,
        budget=PassBudget(args.budget, *args.inputs) if args.budget else None,
    )


async def _frames(frames: Sequence[Frame], fps: float) -> AsyncIterator[tuple[float, Frame]]:
    for k, frame in enumerate(frames, start=1):
        yield k / fps, frame


async def _pipelined_fps(
    pipe: TrackingPipeline, frames: Sequence[Frame], rate: float, overlap: bool = True
) -> float:
    """Frames per second of the pipelined tracker over `frames` (footage at `rate` frames per second)."""
    async with AsyncTrackingPipeline(pipe, overlap=overlap) as ap:
        start = time.perf_counter()
        count = 0
        async for _ in ap.track(_frames(frames, rate)):
            count += 1
        return count / (time.perf_counter() - start)


def _association_ms(detections: int, actors: int, seed: int) -> float:
    """Mean Tracker.update time with given encodings, `actors` crowded actors among `detections` people."""
    rng = np.random.default_rng(seed)
    dim = 128
    looks = rng.normal(size=(detections, dim))
    looks /= np.linalg.norm(looks, axis=1, keepdims=True)
    tracker = Tracker(TrackerConfig(seed=seed))
    boxes: list[Box] = [(20.0 + 28.0 * k, 100.0 + 3.0 * (k % 4), 40.0, 100.0) for k in range(detections)]
    for a in range(actors):
        tracker.enroll(f"actor{a + 1}", boxes[3 * a + 1], np.repeat(looks[3 * a + 1][None], 40, 0))
    times = []
    for step in range(200):
        noisy = looks + rng.normal(scale=0.05, size=looks.shape)
        noisy = (noisy / np.linalg.norm(noisy, axis=1, keepdims=True)).astype(np.float32)
        dets = [Detection((x + step % 3, y, w, h), 0.9) for x, y, w, h in boxes]
        start = time.perf_counter()
        tracker.update(dets, noisy, BENCH_SIZE, t=(step + 1) / 30.0)
        times.append(time.perf_counter() - start)
    return statistics.fmean(times[20:]) * 1e3


def _recall(
    args: argparse.Namespace, detector: RoiDetector, embedder: Embedder, root: Path
) -> dict[str, dict[str, float]]:
    """Per sequence: recall of the annotated person (visible frames with a tracked box of IoU >= 0.5)
    and the benchmark's TP and FP ratios over every frame after the enrollment (product.md), and the
    crops embedded per frame."""
    out: dict[str, dict[str, float]] = {}
    for name in RECALL_SEQUENCES:
        footage = Footage.open(root / name)
        truth = footage.truth or []
        pipe = _pipeline(args, detector, embedder)
        visible = found = embedded = 0
        outcomes: Counter[str] = Counter()
        for k, frame in enumerate(footage.frames()):
            if k == 0:
                first = truth[0]
                if first is None:
                    raise DataError(f"{footage.path}: the target is hidden in the first frame")
                _enroll_actors(pipe, frame, first, args.recall_actors)
                continue
            obs = pipe.step(frame, k / footage.fps)["actor1"]
            embedded += pipe.last_times.embedded
            score = score_frame(obs.visible_box, truth[k], frame_size(frame))
            outcomes[score.outcome] += 1
            if truth[k] is not None:
                visible += 1
                found += score.outcome == "TP"
        scored = max(sum(outcomes.values()), 1)
        out[name] = {
            "recall": found / max(visible, 1),
            "TP": outcomes["TP"] / scored,
            "FP": outcomes["FP"] / scored,
            "frames": float(scored),
            "embedded": embedded / scored,
        }
    return out


def _speed(
    args: argparse.Namespace, detector: RoiDetector, embedder: Embedder, root: Path, floor_model: Path
) -> dict[str, Any]:
    """Per-stage latency and throughput on the first frames of the speed sequence at BENCH_SIZE, and
    the pipelined frame time against the floor (one fp32 416 x 416 detector pass, timed half just
    before and half just after the pipelined run)."""
    footage = Footage.open(root / SPEED_SEQUENCE)
    raw = [f for _, f in zip(range(args.frames + 1), footage.frames(), strict=False)]
    frames, sx, sy = _resized(raw, BENCH_SIZE)
    first = footage.first_box()
    if first is None:
        raise DataError(f"{footage.path}: no annotated box")
    first = (first[0] * sx, first[1] * sy, first[2] * sx, first[3] * sy)

    stages: list[StageTimes] = []
    plans: list[DetectionPlan] = []
    sync: dict[str, float] = {}
    if not args.no_sync:
        pipe = _pipeline(args, detector, embedder)
        _enroll_actors(pipe, frames[0], first, args.actors)
        start, start_cpu = time.perf_counter(), time.process_time()
        for k, frame in enumerate(frames[1:], start=1):
            pipe.step(frame, k / footage.fps)
            stages.append(pipe.last_times)
            plans.append(pipe.last_plan)
        fps_sync = len(stages) / (time.perf_counter() - start)
        sync = {"fps_sync": fps_sync, "cpu_ms": (time.process_time() - start_cpu) * 1e3 / len(stages)}

    pipe = _pipeline(args, detector, embedder)
    _enroll_actors(pipe, frames[0], first, args.actors)
    floor = Floor(floor_model, args.floor_threads, frames[0], args.spinning)
    floor.sample(PASSES // 2)
    start_cpu = time.process_time()
    fps = asyncio.run(_pipelined_fps(pipe, frames[1:], footage.fps, args.overlap))
    pipelined_cpu_ms = (time.process_time() - start_cpu) * 1e3 / max(len(frames) - 1, 1)
    floor.sample(PASSES - PASSES // 2, warm_up=1)
    frame_ms = 1e3 / fps
    result: dict[str, Any] = {
        "floor_ms": round(floor.ms, 2),
        "frame_ms": round(frame_ms, 2),
        "frame_ratio": round(frame_ms / floor.ms, 3),
        "floor_threads": args.floor_threads,
        "overlap": args.overlap,
        "floor_range_ms": [round(min(floor.samples_ms), 2), round(max(floor.samples_ms), 2)],
        "fps": round(fps, 2),
        "cpu_ms_per_frame_pipelined": round(pipelined_cpu_ms, 2),
        "actors": len(pipe.tracker.actors),
        "frames": len(frames) - 1,
        "frame_size": list(BENCH_SIZE),
    }
    if not stages:
        return result
    sync_ms = 1e3 / sync["fps_sync"]
    return result | {
        "frame_sync_ms": round(sync_ms, 2),
        "frame_sync_ratio": round(sync_ms / floor.ms, 3),
        "fps_sync": round(sync["fps_sync"], 2),
        "cpu_ms_per_frame": round(sync["cpu_ms"], 2),
        "detect_ms": round(statistics.fmean(s.detect_ms for s in stages), 2),
        "embed_ms": round(statistics.fmean(s.embed_ms for s in stages), 2),
        "associate_ms": round(statistics.fmean(s.associate_ms for s in stages), 3),
        "associate_20_ms": round(_association_ms(20, 3, args.seed), 3),
        "detections_mean": round(statistics.fmean(s.detections for s in stages), 1),
        "embedded_mean": round(statistics.fmean(s.embedded for s in stages), 2),
        "full_frame_share": round(statistics.fmean(p.full_frame for p in plans), 3),
        "detector_pixels_mean": round(statistics.fmean(_pixels(p, args.inputs) for p in plans)),
    }


def _pixels(plan: DetectionPlan, inputs: tuple[int, int]) -> int:
    """Network-input pixels of one frame's detector passes at BENCH_SIZE."""
    full_input, roi_input = inputs
    return plan.full_frame * full_frame_pixels(BENCH_SIZE, full_input) + len(plan.rois) * roi_input**2


def _run(args: argparse.Namespace) -> int:
    from lookout.vision.build import model_file
    from lookout.vision.factory import DETECTOR_MODEL, load_detector, load_embedder

    settings = settings_from_args(args)
    chosen = {"precision": args.precision, "threads": args.threads, "embedder_threads": args.embedder_threads}
    vision = settings.vision.model_copy(update={k: v for k, v in chosen.items() if v is not None})
    settings = settings.model_copy(update={"vision": vision})
    args.threads, args.spinning = vision.threads, vision.spinning
    args.floor_threads = args.floor_threads or vision.threads
    args.overlap = vision.overlap and not args.no_overlap
    args.roi_scale = settings.vision.roi_scale
    args.inputs = (settings.vision.detector_input, settings.vision.roi_input)
    if args.budget is None:
        args.budget = settings.vision.detector_budget
    args.embedder = args.embedder or settings.vision.embedder
    root = Path(args.data) if args.data else settings.data / "tracking"
    detector, embedder = load_detector(settings), load_embedder(settings, args.embedder)
    floor_model = model_file(settings, DETECTOR_MODEL)
    result: dict[str, Any] = {} if args.no_speed else _speed(args, detector, embedder, root, floor_model)
    result.update(
        {
            "precision": vision.precision,
            "threads": vision.threads,
            "embedder_threads": vision.embedder_threads or vision.threads,
            "embedder": args.embedder,
            "rois": not args.no_rois,
            "full_frame_every": args.full_frame_every,
            "budget": args.budget,
            "recall_actors": args.recall_actors,
            "variant": args.variant,
            "overrides": dict(args.set),
        }
    )
    if not args.no_recall:
        per = _recall(args, detector, embedder, root)
        frames_total = sum(r["frames"] for r in per.values())
        result["recall"] = {k: round(r["recall"], 3) for k, r in per.items()}
        result["recall_mean"] = round(statistics.fmean(r["recall"] for r in per.values()), 3)
        for metric in ("TP", "FP"):
            result[metric] = {k: round(r[metric], 3) for k, r in per.items()}
            overall = sum(r[metric] * r["frames"] for r in per.values()) / frames_total
            result[metric + "_overall"] = round(overall, 3)
        embedded = sum(r["embedded"] * r["frames"] for r in per.values()) / frames_total
        result["embedded_per_frame"] = round(embedded, 3)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:18s} {value}")
    return 0


def register(subparsers: Any) -> None:
    """Add `lookout bench pipeline`."""
    parser = subparsers.add_parser("pipeline", help="detector + embedder + tracker latency and throughput")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--data", default=None, help="tracking footage root (default: settings data/tracking)"
    )
    parser.add_argument("--frames", type=int, default=150, help="frames of the speed run")
    parser.add_argument("--actors", type=int, default=3, help="enrolled actors in the speed run")
    parser.add_argument(
        "--embedder",
        choices=("histogram", "cnn", "fused"),
        default=None,
        help="appearance embedder (default: settings); the tracker's appearance gates follow it",
    )
    parser.add_argument(
        "--precision", choices=PRECISIONS, default=None, help="detector model (default: settings)"
    )
    parser.add_argument(
        "--threads", type=int, default=None, metavar="N", help="detector intra-op threads (default: settings)"
    )
    parser.add_argument(
        "--embedder-threads", type=int, default=None, metavar="N", help="CNN embedder intra-op threads"
    )
    parser.add_argument(
        "--floor-threads",
        type=int,
        default=None,
        metavar="N",
        help="intra-op threads of the floor's fp32 pass (default: the detector's --threads)",
    )
    parser.add_argument(
        "--no-overlap",
        action="store_true",
        help="pipelined run without detecting the next frame during association (setting vision.overlap)",
    )
    parser.add_argument(
        "--no-sync", action="store_true", help="skip the one-after-the-other run (frame_sync_*, stage times)"
    )
    parser.add_argument("--no-rois", action="store_true", help="full-frame detector pass only")
    parser.add_argument("--full-frame-every", type=int, default=1, metavar="K")
    parser.add_argument(
        "--budget",
        type=int,
        default=None,
        metavar="PX",
        help="detector pixel budget per frame (default: settings vision.detector_budget; 0: no limit)",
    )
    parser.add_argument(
        "--recall-actors",
        type=int,
        default=1,
        metavar="N",
        help="actors enrolled in the recall run: the annotated person plus the largest other people",
    )
    parser.add_argument("--no-recall", action="store_true", help="skip the recall run over the sequences")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        default="full",
        help="tracker variant: full (default), a Table 2 ablation, or paper (without LookOut's improvements)",
    )
    parser.add_argument(
        "--set",
        type=_override,
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one TrackerConfig field (repeatable), e.g. --set coast_s=0",
    )
    parser.add_argument("--no-speed", action="store_true", help="skip the speed run (recall, TP and FP only)")
    parser.set_defaults(func=_run)


def _override(text: str) -> tuple[str, object]:
    """FIELD=VALUE with VALUE read as true/false, an int, a float or else a string."""
    field, sep, raw = text.partition("=")
    if not sep or not field:
        raise argparse.ArgumentTypeError(f"expected FIELD=VALUE, got {text!r}")
    if raw.lower() in ("true", "false"):
        return field, raw.lower() == "true"
    for convert in (int, float):
        try:
            return field, convert(raw)
        except ValueError:
            continue
    return field, raw
