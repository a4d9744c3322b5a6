"""`lookout sim`: rehearse a script in closed loop over real footage with an emulated gimbal."""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import Progress, TextColumn
from rich.table import Table

from lookout.cli.config import settings_from_args
from lookout.cli.script import EXIT_INVALID
from lookout.errors import ConfigError, ScriptError
from lookout.gimbal.protocols import PROTOCOLS
from lookout.runtime.startup import parse_enroll
from lookout.script.loader import load_script
from lookout.sim.footage import Footage, SequenceFootage, VideoFootage
from lookout.sim.report import ProgressLog, RunReport
from lookout.sim.session import Ablation, RunOutput, SimOptions, simulate
from lookout.sim.speech import parse_say


def parse_size(text: str) -> tuple[int, int]:
    """'640x360' -> (640, 360)."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"size must look like 640x360, got {text!r}") from exc
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def add_sim_options(
    parser: argparse.ArgumentParser, crop: tuple[int, int] | None = None, hfov_deg: float = 90.0
) -> None:
    """The options `lookout sim` and `lookout demo` share."""
    shown = f"{crop[0]}x{crop[1]}" if crop is not None else "16:9, half the footage's width, inside it"
    parser.add_argument("--crop", type=parse_size, default=crop, help=f"guide crop size WxH ({shown})")
    parser.add_argument(
        "--world-hfov", type=float, default=hfov_deg, help=f"field of view of the footage ({hfov_deg:g} deg)"
    )
    parser.add_argument("--fps", type=float, default=None, help="footage frame rate (default: the source's)")
    parser.add_argument("--limit", type=int, default=None, help="simulate at most this many frames")
    parser.add_argument("--compare", action="store_true", help="also run standard control for the plots")
    parser.add_argument("--no-video", action="store_true", help="skip the annotated video")
    parser.add_argument("--enroll", action="append", default=[], metavar="ACTOR=X,Y,W,H",
                        help="enroll an actor from this footage-pixel box on the first frame (repeatable); "
                        "others come from the ground truth (first actor) or walk in (a detection of "
                        "their kind)")  # fmt: skip
    parser.add_argument("--say", action="append", default=[], metavar="SECONDS=PHRASE",
                        help="speak this phrase (espeak-ng) at this time, heard by the recogniser "
                        "(repeatable)")  # fmt: skip
    parser.add_argument("--wav", type=Path, default=None, help="16 kHz mono WAV heard from t = 0")
    parser.add_argument("--free-yaw", action="store_true",
                        help="let the gimbal turn past the world's edge (the crop stops there)")  # fmt: skip


def open_footage(sequence: Path | None, video: Path | None, fps: float | None) -> Footage:
    """The world footage named on the command line."""
    if sequence is not None:
        return SequenceFootage(sequence, fps)
    if video is not None:
        return VideoFootage(video, fps)
    raise ConfigError("give --sequence DIR or --video FILE")


def run_simulation(
    args: argparse.Namespace, script: Path, footage: Footage, out: Path, console: Console | None = None
) -> list[RunOutput]:
    """Build the real parts and run the simulation the arguments describe, showing its progress (a bar
    on a terminal, a log line every few seconds)."""
    from lookout.sim.parts import RealPartsFactory

    settings = settings_from_args(args)
    ablate: Ablation = args.ablate or "full"
    options = SimOptions(
        crop_size=args.crop,
        world_hfov_deg=args.world_hfov,
        free_yaw=args.free_yaw,
        enroll=parse_enroll(args.enroll),
        say=parse_say(args.say),
        wav=args.wav,
        ablate=ablate,
        compare=args.compare,
        realtime_pty=args.realtime_pty,
        protocol=getattr(args, "protocol", None),
        limit=args.limit,
        video=not args.no_video,
    )
    factory = RealPartsFactory(settings, script)
    console = console or Console()
    if not console.is_terminal:
        return asyncio.run(simulate(footage, out, options, factory, ProgressLog()))
    columns = (*Progress.get_default_columns()[:3], TextColumn("{task.fields[info]}"))
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task("closed loop", total=None, info="starting")

        def show(report: RunReport, left: float | None) -> None:
            info = f"{report.frames} frames" + (f", {report.dropped} dropped" if report.dropped else "")
            info += f", about {left:.0f} s left" if left is not None else ""
            bar.update(task, description=report.label, total=report.total, completed=report.frames
                       + report.dropped, info=info)  # fmt: skip

        return asyncio.run(simulate(footage, out, options, factory, ProgressLog(show)))


def summary_table(runs: list[RunOutput]) -> Table:
    """One row per run and actor: the tracker's own account, framing against ground truth when the footage
    has it, and camera motion."""
    truth = any(run.metrics["actors"] for run in runs)
    table = Table(title="closed-loop rehearsal")
    columns = ["run", "actor", "tracked", "in ellipse"]
    columns += ["in frame*", "in leniency*", "err mean*", "err p95*"] if truth else []
    for column in (*columns, "jerk rms", "jerk 80Hz", "peak acc"):
        table.add_column(column, justify="right")
    for run in runs:
        cam = run.metrics["camera"]
        account = run.metrics.get("summary", {}).get("actors", {})
        for actor in account or {"nobody enrolled": {}}:
            own = account.get(actor, {})
            row = [run.label, actor, _share(own.get("tracked_ratio")), _share(own.get("in_ellipse_ratio"))]
            if truth:
                m = run.metrics["actors"].get(actor)
                row += (
                    [f"{m['in_frame_ratio']:.3f}", f"{m['in_leniency_ratio']:.3f}",
                     f"{m['framing_error_mean']:.3f}", f"{m['framing_error_p95']:.3f}"]
                    if m else ["no truth"] * 4
                )  # fmt: skip
            ticks = run.metrics["camera_ticks"]["jerk_rms_dps3"]
            row += [f"{cam['jerk_rms_dps3']:.1f}", f"{ticks:.1f}", f"{cam['transition_peak_accel_dps2']:.1f}"]
            table.add_row(*row)
    if truth:
        table.caption = "* against the footage's ground truth"
    return table


def _share(value: float | None) -> str:
    return "none" if value is None else f"{100.0 * value:.0f} %"


def print_outputs(console: Console, runs: list[RunOutput]) -> None:
    """The runs in words, then where each output file is."""
    for run in runs:
        if run.report is not None:
            for line in run.report.lines():
                console.print(line, highlight=False)
    for run in runs:
        for name, path in run.files.items():
            console.print(f"  {run.label:>14} {name:<14} {path}")


def _sim(args: argparse.Namespace) -> int:
    try:
        load_script(args.script)  # an invalid script is refused (exit 2) before any footage is opened
    except ScriptError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_INVALID
    footage = open_footage(args.sequence, args.video, args.fps)
    runs = run_simulation(args, args.script, footage, args.out)
    console = Console()
    console.print(summary_table(runs))
    print_outputs(console, runs)
    return 0


def register(subparsers: Any) -> None:
    """Add the `sim` command."""
    parser = subparsers.add_parser("sim", help="closed-loop rehearsal of a script over footage")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--sequence", type=Path, help="annotated sequence folder (img/, annotations.csv)")
    source.add_argument("--video", type=Path, help="any video file")
    parser.add_argument("--script", type=Path, required=True, help="script JSON file")
    parser.add_argument("--ablate", choices=["standard", "binary-weights"], default=None)
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    add_sim_options(parser)
    parser.add_argument("--realtime-pty", action="store_true", help="gimbal emulator on a pty, in real time")
    parser.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default=None,
        help="in real time, through this protocol's driver and its emulator on the real transport"
        " (mavlink: UDP on loopback; simplebgc is --realtime-pty)",
    )
    parser.set_defaults(func=_sim)
