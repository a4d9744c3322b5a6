"""`lookout demo`: the whole loop on real footage (OpenCV's vtest.avi), emulated gimbal, no hardware."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.panel import Panel

from lookout.cli.config import settings_from_args
from lookout.cli.sim import add_sim_options, print_outputs, run_simulation, summary_table
from lookout.errors import ConfigError
from lookout.settings import REPO_ROOT
from lookout.sim.demo_data import demo_video
from lookout.sim.footage import VideoFootage

DEMO_SCRIPT = REPO_ROOT / "examples" / "demo-walker.json"
DEMO_CROP = (480, 360)
DEMO_HFOV_DEG = 80.0


def _demo(args: argparse.Namespace) -> int:
    console = Console()
    args.realtime_pty = not args.in_process
    settings = settings_from_args(args)
    script = args.script or DEMO_SCRIPT
    if not script.is_file():
        raise ConfigError(f"{script}: demo script not found")
    with console.status("fetching the demo footage (opencv-doc's vtest.avi)"):
        video = demo_video(settings.cache)
    with console.status("building models if missing"):
        ensure_models(settings)
    footage = VideoFootage(video, args.fps)
    out: Path = args.out or settings.cache / "demo" / "run"
    mode = "gimbal emulator on a pseudo-terminal, real time" if args.realtime_pty else "in-process emulator"
    console.print(
        f"[bold]LookOut demo[/]: {footage.name} ({footage.size[0]}x{footage.size[1]}, {footage.fps:g} fps, "
        f"{footage.count} frames), script {script.name}, {mode}"
    )
    runs = run_simulation(args, script, footage, out, console)
    console.print(summary_table(runs))
    cam = runs[0].metrics["camera"]
    console.print(
        Panel(
            f"camera speed rms {cam['speed_rms_dps']:.2f} deg/s, "
            f"accel rms {cam['accel_rms_dps2']:.1f} deg/s^2, "
            f"jerk rms {cam['jerk_rms_dps3']:.0f} deg/s^3\noutputs in {out}",
            title="summary",
        )
    )
    print_outputs(console, runs)
    return 0


def ensure_models(settings: Any) -> None:
    """Build the detector and embedder model files when they are missing."""
    from lookout.sim.parts import ensure_models as build

    build(settings)


def register(subparsers: Any) -> None:
    """Add the `demo` command."""
    parser = subparsers.add_parser("demo", help="the whole loop on real footage with the emulated gimbal")
    parser.add_argument("--script", type=Path, default=None, help=f"script file (default {DEMO_SCRIPT.name})")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default: <cache>/demo/run)")
    parser.add_argument("--in-process", action="store_true", help="step the emulator in sim time instead")
    add_sim_options(parser, DEMO_CROP, DEMO_HFOV_DEG)
    parser.set_defaults(func=_demo, ablate=None)
