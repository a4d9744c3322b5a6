"""`lookout bench failsafe`: time to zero speed after each process fault, on the emulated board's clock."""

from __future__ import annotations

import argparse
import json
import statistics
from typing import Any

from lookout.errors import GimbalError
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.faults import FAULTS, measure
from lookout.gimbal.pty_server import PtyServer

ROWS = [
    (loop, fault)
    for loop in ("process", "thread")
    for fault in FAULTS
    if loop == "process" or "host" in fault
]
"""Every (loop, fault) pair that exists: the thread loop has no control process to fault."""


def run(rows: list[tuple[str, str]], repeat: int) -> dict[str, Any]:
    """Per row: driven and turning times (ms, max and median), who stopped it, what was reported."""
    out: dict[str, Any] = {}
    for loop, fault in rows:
        results = []
        for _ in range(repeat):
            with PtyServer(Emulator(EmulatorConfig(tau_s=0.03, latency_s=0.005))) as server:
                results.append(measure(server, loop, fault))
        driven = [r.driven_s * 1e3 for r in results]
        turning = [r.turning_s * 1e3 for r in results]
        out[f"{loop}/{fault}"] = {
            "runs": repeat,
            "driven_ms_max": round(max(driven), 1),
            "driven_ms_median": round(statistics.median(driven), 1),
            "turning_ms_max": round(max(turning), 1),
            "released": sum(r.released for r in results),
            "board_stopped": sum(r.board_trips > 0 for r in results),
            "reported": sorted({k for r in results for k in r.kinds() if k != "exited"}),
        }
    return out


def _handler(args: argparse.Namespace) -> int:
    loops = args.loop.split(",")
    rows = [(loop, fault) for loop, fault in ROWS if loop in loops]
    if not rows:
        raise GimbalError(f"--loop: no fault rows for {args.loop!r} (process, thread)")
    result = run(rows, args.repeat)
    if args.json:
        print(json.dumps(result))
        return 0
    head = ("loop/fault", "driven max ms", "median", "turning max", "released", "board")
    print("{:<22} {:>13} {:>7} {:>11} {:>8} {:>5}".format(*head))
    for name, r in result.items():
        runs = r["runs"]
        print(
            f"{name:<22} {r['driven_ms_max']:13.1f} {r['driven_ms_median']:7.1f} {r['turning_ms_max']:11.1f}"
            f" {r['released']:>4}/{runs:<3} {r['board_stopped']:>3}/{runs}  {', '.join(r['reported'])}"
        )
    return 0


def register(subparsers: Any) -> None:
    """Add `lookout bench failsafe`."""
    parser = subparsers.add_parser(
        "failsafe", help="time to zero speed after each process fault (pty emulator)"
    )
    parser.add_argument("--repeat", type=int, default=5, help="runs per fault")
    parser.add_argument(
        "--loop", default="process,thread", help="comma list of control loops: process, thread"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_handler)
