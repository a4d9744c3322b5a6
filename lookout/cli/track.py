"""`lookout track SEQ --out FILE`: track enrolled actors through footage and write their boxes."""

from __future__ import annotations

import argparse
import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from lookout.cli.config import settings_from_args
from lookout.errors import ConfigError, DataError
from lookout.observations import ActorObservation, Box
from lookout.tracking.config import VARIANTS, TrackerConfig, appearance_gates
from lookout.tracking.enrollment import Point
from lookout.tracking.footage import Footage, with_fps
from lookout.tracking.pipeline import TrackingPipeline, embedder_kind
from lookout.tracking.tracker import Tracker


def _numbers(text: str, count: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count:
        raise ConfigError(f"{what}: expected {count} comma-separated numbers, got {text!r}")
    return values


def _enrollments(args: argparse.Namespace, footage: Footage) -> list[tuple[Box | None, Point | None]]:
    """(box, point) per actor, boxes given 1-based as in annotations and returned 0-based."""
    boxes: list[tuple[Box | None, Point | None]] = []
    for text in args.enroll or []:
        x, y, w, h = _numbers(text, 4, "--enroll")
        if w <= 0 or h <= 0:
            raise ConfigError(f"--enroll: box {text!r} has no area")
        boxes.append(((x - 1, y - 1, w, h), None))
    for text in args.enroll_point or []:
        px, py = _numbers(text, 2, "--enroll-point")
        boxes.append((None, (px - 1, py - 1)))
    if not boxes:
        first = footage.first_box()
        if first is None or (footage.truth and footage.truth[0] is None):
            raise DataError(f"{footage.path}: no annotated box in the first frame; give --enroll x,y,w,h")
        boxes.append((first, None))
    return boxes


HELD = "held"
"""CSV state of a tracked actor whose box is the tracker's estimate (coasting, template), not a detection."""


def _write_csv(out: TextIO, rows: Sequence[tuple[int, int, ActorObservation]]) -> None:
    writer = csv.writer(out)
    writer.writerow(["frame", "actor", "state", "x", "y", "w", "h"])
    for frame, _, obs in rows:
        box = obs.estimated_box
        coords = ["", "", "", ""] if box is None else [f"{box[0] + 1:.1f}", f"{box[1] + 1:.1f}"]
        if box is not None:
            coords += [f"{box[2]:.1f}", f"{box[3]:.1f}"]
        state = obs.state if obs.measured else HELD
        writer.writerow([frame, obs.actor, state, *coords])


def _write_mot(out: TextIO, rows: Sequence[tuple[int, int, ActorObservation]]) -> None:
    for frame, ident, obs in rows:
        if obs.visible and obs.box is not None:
            x, y, w, h = obs.box
            out.write(f"{frame},{ident},{x + 1:.2f},{y + 1:.2f},{w:.2f},{h:.2f},1,-1,-1,-1\n")


def _track(args: argparse.Namespace) -> int:
    from lookout.vision.factory import load_detector, load_embedder
    from lookout.vision.roi import pass_budget

    settings = settings_from_args(args)
    footage = with_fps(Footage.open(Path(args.sequence)), args.fps)
    enrollments = _enrollments(args, footage)
    embedder = load_embedder(settings, args.embedder)
    config = TrackerConfig.ablated(
        args.ablation,
        seed=args.seed,
        roi_scale=settings.vision.roi_scale,
        **appearance_gates(embedder_kind(embedder)),
    )
    pipeline = TrackingPipeline(
        load_detector(settings),
        embedder,
        Tracker(config),
        use_rois=not args.no_rois,
        full_frame_every=args.full_frame_every,
        budget=pass_budget(settings.vision),
    )
    actors = [f"actor{k + 1}" for k in range(len(enrollments))]
    rows: list[tuple[int, int, ActorObservation]] = []
    for index, frame in enumerate(footage.frames(), start=1):
        if args.frames and index > args.frames:
            break
        if index == 1:
            for ident, (actor, (box, point)) in enumerate(zip(actors, enrollments, strict=True), start=1):
                enrolled = pipeline.enroll(frame, actor, box=box, point=point, t=0.0)
                rows.append((index, ident, ActorObservation(actor, enrolled, "tracked")))
            continue
        observations = pipeline.step(frame, (index - 1) / footage.fps)
        rows.extend((index, k, observations[a]) for k, a in enumerate(actors, start=1))
    if not rows:
        raise DataError(f"{footage.path}: no frames")
    out_path = Path(args.out)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with out_path.open("w", newline="") as out:
        (_write_mot if args.format == "mot" else _write_csv)(out, rows)
    frames = rows[-1][0]
    print(f"tracked {len(actors)} actor(s) over {frames} frames -> {out_path}")
    return 0


def register(subparsers: Any) -> None:
    """Add the `track` command."""
    parser = subparsers.add_parser("track", help="track enrolled actors through a sequence or video")
    parser.add_argument("sequence", metavar="SEQ", help="img/+annotations.csv folder, MOT folder or video")
    parser.add_argument("--enroll", action="append", metavar="X,Y,W,H", help="enroll the actor in this box")
    parser.add_argument("--enroll-point", action="append", metavar="X,Y", help="enroll the person here")
    parser.add_argument(
        "--out",
        required=True,
        help="output file: CSV (frame, actor, state, x, y, w, h; 1-based pixels; state 'held' when the box is"
        " the tracker's estimate through a missed detection) or, with --format mot, detector boxes only",
    )
    parser.add_argument("--format", choices=("csv", "mot"), default="csv")
    parser.add_argument(
        "--embedder",
        choices=("histogram", "cnn", "fused"),
        default=None,
        help="appearance embedder (default: settings); the tracker's appearance gates follow it",
    )
    parser.add_argument(
        "--ablation",
        choices=VARIANTS,
        default="full",
        help="a Table 2 tracker variant, or 'paper' (the paper's tracker without LookOut's improvements)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the gallery thinning")
    parser.add_argument("--no-rois", action="store_true", help="full-frame detector pass only")
    parser.add_argument("--full-frame-every", type=int, default=1, metavar="K")
    parser.add_argument("--frames", type=int, default=0, help="stop after this many frames")
    parser.add_argument(
        "--fps",
        type=float,
        default=None,
        help="frame rate of the footage, for the tracker's durations (default: a video's own; else the"
        " number before 'fps' in the folder's path, as in uav123_10fps; else 30)",
    )
    parser.set_defaults(func=_track)
