"""`lookout replay TAKE`: the script runner and controller again over a recorded take, with changes."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import Any

from lookout.cli.config import settings_from_args


def _replay(args: argparse.Namespace) -> int:
    from lookout.recording import JsonlWriter, write_json_atomic
    from lookout.runtime.replay import (
        apply_sets,
        controller_config,
        load_take,
        replay,
        replay_metrics,
        retracked,
    )
    from lookout.settings import Settings
    from lookout.sim.plots import plot_command_comparison, plot_framing

    take = load_take(Path(args.take))
    controller, settings_data = apply_sets(take.info["controller"], take.info.get("settings", {}), args.set)
    config = controller_config(controller, args.controller)
    records = None
    if args.retrack:
        base = settings_from_args(args).model_dump()
        settings = Settings(**{**base, **settings_data, "data": base["data"], "cache": base["cache"],
                               "models": base["models"]})  # fmt: skip
        records = asyncio.run(retracked(take, settings))
    frames = replay(take, config, records)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    with JsonlWriter(out / "replay.jsonl") as log:
        for f in frames:
            log.write({"t": f.t, "mode": f.mode, "recorded": f.recorded, "replayed": f.replayed,
                       "recorded_error": f.recorded_error, "replayed_error": f.replayed_error})  # fmt: skip
    metrics = replay_metrics(frames)
    metrics.update(
        take=str(take.folder), set=list(args.set), controller=args.controller, retrack=args.retrack
    )
    write_json_atomic(out / "metrics.json", metrics)
    t = [f.t - frames[0].t for f in frames] if frames else []
    title = f"{take.folder.name}: recorded vs replayed" + (f" ({', '.join(args.set)})" if args.set else "")
    recorded, replayed = [f.recorded for f in frames], [f.replayed for f in frames]
    plot_command_comparison(t, recorded, replayed, out / "commands.png", title)
    plot_framing(
        {
            "recorded": (t, [f.recorded_error for f in frames]),
            "replayed": (t, [f.replayed_error for f in frames]),
        },
        out / "framing.png",
        title,
    )
    print(
        f"replayed {metrics['frames']} frames ({metrics['automatic_frames']} automatic): commands differ by "
        f"at most {metrics['max_command_diff_dps']:.6g} deg/s (rms {metrics['rms_command_diff_dps']:.4g}), "
        f"{metrics['frames_with_changed_command']} frames changed"
    )
    print(f"outputs in {out}: metrics.json, replay.jsonl, commands.png, framing.png")
    return 0


def register(subparsers: Any) -> None:
    """Add the `replay` command."""
    p = subparsers.add_parser("replay", help="rerun the runner and controller over a recorded take")
    p.add_argument("take", metavar="TAKE", help="a take folder written by lookout run")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="a change, e.g. control.eta_x=0.1 (repeatable)")  # fmt: skip
    p.add_argument("--controller", choices=["full", "standard", "binary-weights"], default=None,
                   help="controller variant (default: the recorded one)")  # fmt: skip
    p.add_argument("--retrack", action="store_true", help="track the recorded guide video again")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=_replay)
