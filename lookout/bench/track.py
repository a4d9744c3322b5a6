"""`lookout bench track`: LookOut's tracker, its ablations and peer trackers on annotated footage."""

from __future__ import annotations

import argparse
import json
import platform
from collections import defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from lookout.bench import peers, report, sheets, table_console
from lookout.bench.cache import Recording
from lookout.bench.harness import ActorRun, blank_source, image_source, run_actor
from lookout.bench.record import Perception, RoiMode, load_or_record
from lookout.bench.sequences import Sequence as BenchSequence
from lookout.bench.sequences import load_all
from lookout.cli.config import settings_from_args
from lookout.errors import ConfigError
from lookout.settings import Settings

DEFAULT_RUNS = 40
SHEET_WINDOWS = 4
"""Failure windows per contact sheet (the longest runs of FP frames)."""


def register(sub: Any) -> None:
    """Add `lookout bench track`."""
    parser = sub.add_parser(
        "track", help="tracker benchmark: LookOut, its ablations and peers on real footage"
    )
    parser.add_argument(
        "--data", type=Path, default=None, help="folder of sequences (default: <data>/tracking)"
    )
    parser.add_argument(
        "--trackers",
        type=lambda s: [t.strip() for t in s.split(",") if t.strip()],
        default=None,
        help=f"comma-separated trackers (default: all): {', '.join(peers.TRACKERS)}",
    )
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS, help="seeded runs of LookOut's trackers")
    parser.add_argument("--out", type=Path, default=None, help="write the JSON result here")
    parser.add_argument("--sheets", type=Path, default=None, help="write contact sheets of failures here")
    parser.add_argument(
        "--roi", choices=("lookout", "none"), default="lookout", help="ROI passes of the shared detections"
    )
    parser.add_argument("--threads", type=int, default=1, help="onnxruntime threads (1 for the comparison)")
    parser.add_argument(
        "--embedder",
        choices=("histogram", "cnn", "fused"),
        default=None,
        help="appearance embedder (default: the settings', fused); LookOut's gates follow its kind",
    )
    parser.add_argument(
        "--fps",
        type=float,
        default=None,
        help="treat every sequence as this many frames per second (default: each its own: seqinfo.ini's"
        " frameRate, else the number before 'fps' in its path, else 30)",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.runs < 1:
        raise ConfigError("--runs must be at least 1")
    base = settings_from_args(args)
    overrides: dict[str, Any] = {"threads": args.threads, "embedder": args.embedder or base.vision.embedder}
    settings = settings_from_args(args, vision=base.vision.model_copy(update=overrides))
    data = args.data or settings.data / "tracking"
    sequences = load_all(data, args.fps)
    names = args.trackers or list(peers.TRACKERS)
    unknown = [n for n in names if n not in peers.TRACKERS]
    if unknown:
        raise ConfigError(f"unknown tracker(s) {', '.join(unknown)}; known: {', '.join(peers.TRACKERS)}")
    unavailable = {n: why for n in names if (why := peers.unavailable(n)) is not None}
    runnable = [n for n in names if n not in unavailable]
    console = Console(stderr=True)
    for name, why in unavailable.items():
        console.print(f"[yellow]skipping {name}: {why}")
    identity, perception = load_perception(settings)
    result, runs, recordings = benchmark(
        sequences,
        runnable,
        args.runs,
        (identity, perception),
        settings.cache,
        args.roi,
        console,
        embedder=settings.vision.embedder,
    )
    result["unavailable"] = unavailable
    result["command"] = (
        f"lookout bench track --data {data} --trackers {','.join(names)} --runs {args.runs} --roi {args.roi}"
        f" --threads {args.threads}" + (f" --fps {args.fps:g}" if args.fps else "")
    )
    _print_tables(table_console(), result, sequences)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    if args.sheets:
        _write_sheets(args.sheets, sequences, recordings, runs, console)
    return 0


def benchmark(
    sequences: Sequence[BenchSequence],
    trackers: Sequence[str],
    n_runs: int,
    perception: tuple[dict[str, object], Callable[[], Perception]],
    cache_dir: Path,
    roi: RoiMode,
    console: Console,
    embedder: str = peers.DEFAULT_EMBEDDER,
) -> tuple[dict[str, Any], list[ActorRun], dict[str, Recording]]:
    """Record (or load) every sequence, run every tracker on every actor, and aggregate.

    `perception` is the cache identity of the detector and embedder and a loader for them (called
    only when a recording is missing); `embedder` is that embedder's kind (LookOut's gates follow it).
    """
    identity, load = perception
    all_runs: list[ActorRun] = []
    recordings: dict[str, Recording] = {}
    work = sum(len(s.actors) * (n_runs if t in peers.SEEDED else 1) for s in sequences for t in trackers)
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        frames_task = progress.add_task("recording", total=None)
        runs_task = progress.add_task("tracking", total=work)
        for seq in sequences:
            progress.update(frames_task, description=f"recording {seq.name}", total=len(seq), completed=0)
            recording, _ = load_or_record(
                seq,
                load,
                identity,
                cache_dir,
                roi,
                on_frame=lambda: progress.advance(frames_task),
                embedder=embedder,
            )
            recordings[seq.name] = recording
            for name in trackers:
                progress.update(runs_task, description=f"{name} on {seq.name}")
                for seed in range(n_runs if name in peers.SEEDED else 1):
                    for actor in seq.actors:
                        tracker = peers.make(name, seed, embedder)
                        source = image_source(seq) if tracker.uses_frames else blank_source(seq)
                        all_runs.append(run_actor(tracker, seq, actor, recording, source, seed))
                        progress.advance(runs_task)
    return _aggregate(sequences, trackers, all_runs, n_runs, roi, identity), all_runs, recordings


def load_perception(settings: Settings) -> tuple[dict[str, object], Callable[[], Perception]]:
    """The cache identity (settings, model digests) of the configured detector and embedder, and a
    loader for them."""
    from lookout.vision import build, factory

    v = settings.vision
    identity: dict[str, object] = {"vision": v.model_dump(mode="json")}
    detector = sorted(set(factory.detector_models(v.precision)))
    models = detector + ([factory.EMBEDDER_MODEL] if v.embedder != "histogram" else [])
    for model in models:
        identity[model] = build.sha256_file(build.model_file(settings, model))

    def load() -> Perception:
        return Perception(factory.load_detector(settings), factory.load_embedder(settings))

    return identity, load


def _aggregate(
    sequences: Sequence[BenchSequence],
    trackers: Sequence[str],
    runs: Sequence[ActorRun],
    n_runs: int,
    roi: RoiMode,
    identity: dict[str, object],
) -> dict[str, Any]:
    truths = report.truths_of(sequences)
    kinds = {s.name: s.kind for s in sequences}
    by_tracker: dict[str, list[ActorRun]] = defaultdict(list)
    by_seq: dict[tuple[str, str], list[ActorRun]] = defaultdict(list)
    for run in runs:
        by_tracker[run.tracker].append(run)
        by_seq[(run.sequence, run.tracker)].append(run)
    groups: dict[str, dict[str, Any]] = {}
    for kind in sorted(set(kinds.values())):
        groups[kind] = {
            t: report.summarise([r for r in by_tracker[t] if kinds[r.sequence] == kind], truths)
            for t in trackers
        }
    failures = {
        t: [vars_of(w) for r in by_tracker[t] if r.seed == 0 for w in report.failure_windows(r)[:5]]
        for t in trackers
    }
    return {
        "summary": {t: report.summarise(by_tracker[t], truths) for t in trackers},
        "groups": groups,
        "sequences": {
            s.name: {t: report.sequence_counts(by_seq[(s.name, t)], truths) for t in trackers}
            for s in sequences
        },
        "failures": failures,
        "runs": n_runs,
        "roi": roi,
        "perception": identity,
        "machine": f"{platform.machine()} {platform.python_implementation()} {platform.python_version()}",
    }


def vars_of(window: report.Window) -> dict[str, object]:
    """A failure window as JSON."""
    return {
        "sequence": window.sequence,
        "actor": window.actor,
        "outcome": window.outcome,
        "start": window.start,
        "end": window.end,
        "frames": window.frames,
    }


def _print_tables(console: Console, result: dict[str, Any], sequences: Sequence[BenchSequence]) -> None:
    columns = ("TP", "MT", "FP", "D", "T_ms", "F")
    for kind, summary in result["groups"].items():
        frames = sum(s.scored_frames() for s in sequences if s.kind == kind)
        table = Table(title=f"{kind}-target sequences together ({frames} scored frames)")
        table.add_column("tracker", no_wrap=True)
        for c in columns:
            table.add_column(c, justify="right")
        for name, row in summary.items():
            table.add_row(
                name, *(f"{row[c]:.3f}" if c in ("TP", "MT", "FP", "F") else f"{row[c]:.1f}" for c in columns)
            )
        console.print(table)
    table = Table(title="per sequence (mean frame counts over runs)")
    for c in ("sequence", "tracker", "frames", "TP", "MT", "FP", "D", "T_ms", "F"):
        table.add_column(c, justify="left" if c in ("sequence", "tracker") else "right", no_wrap=True)
    for seq, per in result["sequences"].items():
        for name, row in per.items():
            table.add_row(
                seq,
                name,
                f"{row['frames']:.0f}",
                f"{row['TP']:.1f}",
                f"{row['MT']:.1f}",
                f"{row['FP']:.1f}",
                f"{row['D']:.1f}",
                f"{row['T_ms']:.1f}",
                f"{row['F']:.3f}",
            )
    console.print(table)


def _write_sheets(
    folder: Path,
    sequences: Sequence[BenchSequence],
    recordings: dict[str, Recording],
    runs: Sequence[ActorRun],
    console: Console,
) -> None:
    by_name = {s.name: s for s in sequences}
    for run in runs:
        if run.seed != 0 or by_name[run.sequence].kind != "single":
            continue
        windows = report.failure_windows(run)[:SHEET_WINDOWS]
        if not windows:
            continue
        safe = run.sequence.replace("/", "__")
        path = folder / f"{run.tracker}-{safe}.png"
        sheets.write_sheet(path, by_name[run.sequence], recordings[run.sequence], run, windows)
        console.print(f"contact sheet: {path}")
