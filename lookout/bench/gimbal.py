"""`lookout bench gimbal`: control-loop period accuracy over a real link while another thread burns CPU."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import os
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np

from lookout.errors import GimbalError
from lookout.gimbal.driver_config import driver_config
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.mavlink.udp_server import free_udp_port
from lookout.gimbal.protocols import PROTOCOLS, make_gimbal
from lookout.gimbal.simplebgc import SimpleBGCGimbal
from lookout.settings import REPO_ROOT

SLICE_S = 0.025
IDLE_S = 0.008  # a 25 ms inference, then the rest of a ~30 fps frame


def _burn_python(stop: threading.Event) -> None:
    """Pure-Python work in 25 ms slices: holds the GIL except when the interpreter forces a switch."""
    while not stop.is_set():
        end = time.perf_counter() + SLICE_S
        x = 0
        while time.perf_counter() < end:
            for i in range(200):
                x += i * i
        time.sleep(IDLE_S)


def _burn_numpy(stop: threading.Event) -> None:
    """One BLAS matrix product of about 25 ms per slice: releases the GIL while it runs."""
    rng = np.random.default_rng(0)
    n = 128
    a = rng.standard_normal((n, n))
    while True:  # grow the matrices until one product takes about a slice
        start = time.perf_counter()
        a @ a
        took = time.perf_counter() - start
        if took >= SLICE_S / 8 or n >= 4096:
            break
        n *= 2
        a = rng.standard_normal((n, n))
    n = min(4096, max(64, int(n * (SLICE_S / max(took, 1e-6)) ** (1 / 3))))
    a = rng.standard_normal((n, n))
    while not stop.is_set():
        a @ a
        time.sleep(IDLE_S)


BURNERS = {"none": None, "python": _burn_python, "numpy": _burn_numpy}


def _start_emulator(protocol: str) -> tuple[subprocess.Popen[str], str]:
    """`lookout gimbal emulate` for `protocol` in its own process; the address its driver opens."""
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    where = ["--udp", str(free_udp_port())] if protocol == "mavlink" else ["--pty"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "lookout", "gimbal", "emulate", "--protocol", protocol, *where],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline().strip()
    kind, _, address = line.partition(" ")
    if kind not in ("PTY", "UDP"):
        proc.kill()
        raise GimbalError(f"emulator did not start: {line!r}")
    return proc, "slcan:" + address if protocol == "dji" else address


async def _run_once(
    protocol: str, port: str, loop_mode: str, burner: str, seconds: float, overrides: dict[str, Any]
) -> dict[str, Any]:
    previous = sys.getswitchinterval()
    gimbal = make_gimbal(protocol, port, driver_config(loop=loop_mode, **overrides))
    stop = threading.Event()
    worker = BURNERS[burner]
    thread = threading.Thread(target=worker, args=(stop,), daemon=True) if worker else None
    try:
        await gimbal.open()
        if thread is not None:
            thread.start()
        loop = asyncio.get_running_loop()
        start = loop.time()
        since = until = 0.0
        while (elapsed := loop.time() - start) < seconds + 0.5:
            if not since and elapsed >= 0.5:
                since = time.perf_counter()  # the first half second warms up and is left out
            gimbal.set_speed(SpeedCommand(yaw_dps=20.0 * math.sin(elapsed)))
            await asyncio.sleep(1 / 30)  # the controller posts at the guide camera's frame rate
        until = time.perf_counter()
        switch_ms = sys.getswitchinterval() * 1000.0
    finally:
        stop.set()
        if thread is not None:
            thread.join()
        await gimbal.close()
        sys.setswitchinterval(previous)
    result: dict[str, Any] = dict(gimbal.wire_stats.summary(since, until))
    if isinstance(gimbal, SimpleBGCGimbal):
        result["write_drops"] = gimbal.write_drops
        result["realtime_priority"] = gimbal.control.realtime
        result["switch_interval_ms"] = switch_ms
    return result


def run(
    seconds: float,
    loops: list[str],
    burners: list[str],
    overrides: dict[str, Any],
    protocol: str = "simplebgc",
) -> dict[str, Any]:
    """Every (loop, burner) run; the headline figures are the first loop under the worst burner.

    The DJI and MAVLink drivers run their control loop as an asyncio task only, so `loops` is
    ["asyncio"] for them whatever was asked.
    """
    if protocol != "simplebgc":
        loops = ["asyncio"]
    runs: dict[str, dict[str, Any]] = {}
    for loop_mode in loops:
        for burner in burners:
            proc, port = _start_emulator(protocol)
            try:
                runs[f"{loop_mode}/{burner}"] = asyncio.run(
                    _run_once(protocol, port, loop_mode, burner, seconds, overrides)
                )
            finally:
                proc.terminate()
                with contextlib.suppress(subprocess.TimeoutExpired):
                    proc.wait(timeout=5)
    headline = max(
        (runs[f"{loops[0]}/{b}"] for b in burners),
        key=lambda r: (r.get("missed_ticks", 0), r.get("period_p99_abs_error_ms", 0.0)),
    )
    return {
        "period_mean_ms": headline.get("period_mean_ms"),
        "period_p99_abs_error_ms": headline.get("period_p99_abs_error_ms"),
        "missed_ticks": headline.get("missed_ticks"),
        "headline": f"{protocol}, {loops[0]} loop, worst of burners {','.join(burners)}",
        "protocol": protocol,
        "seconds": seconds,
        "driver_overrides": overrides,
        "cpu_count": os.cpu_count(),
        "runs": runs,
    }


def _handler(args: argparse.Namespace) -> int:
    loops = args.loop.split(",")
    burners = args.burner.split(",")
    for name in burners:
        if name not in BURNERS:
            raise GimbalError(f"--burner: unknown burner {name!r} (choose from {', '.join(BURNERS)})")
    for name in loops:
        if name not in ("process", "thread", "asyncio"):
            raise GimbalError(f"--loop: unknown loop {name!r} (process, thread or asyncio)")
    overrides: dict[str, Any] = {}
    if args.switch_interval_ms is not None:
        overrides["switch_interval_s"] = (
            args.switch_interval_ms / 1000.0 if args.switch_interval_ms > 0 else None
        )
    if args.spin_ms is not None:
        overrides["spin_s"] = args.spin_ms / 1000.0
    if args.no_rt:
        overrides["rt_priority"] = None
    result = run(args.seconds, loops, burners, overrides, args.protocol)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{'run':<18} {'mean ms':>8} {'p99 |err| ms':>13} {'max |err| ms':>13} {'missed':>7}")
    for name, r in result["runs"].items():
        print(
            f"{name:<18} {r.get('period_mean_ms', float('nan')):8.3f} "
            f"{r.get('period_p99_abs_error_ms', float('nan')):13.3f} "
            f"{r.get('period_max_abs_error_ms', float('nan')):13.3f} {r.get('missed_ticks', 0):7d}"
        )
    return 0


def register(subparsers: Any) -> None:
    """Add `lookout bench gimbal`."""
    parser = subparsers.add_parser("gimbal", help="control-loop timing over a pty under CPU load")
    parser.add_argument("--seconds", type=float, default=60.0, help="measured seconds per run")
    parser.add_argument(
        "--loop", default="process", help="comma list of control loops: process, thread, asyncio"
    )
    parser.add_argument("--burner", default="python,numpy", help="comma list: none, python, numpy")
    parser.add_argument(
        "--switch-interval-ms", type=float, default=None, help="driver's GIL switch interval (0 = leave it)"
    )
    parser.add_argument(
        "--spin-ms", type=float, default=None, help="process and thread loops: spin this long before a tick"
    )
    parser.add_argument(
        "--no-rt", action="store_true", help="process and thread loops: do not ask for SCHED_FIFO"
    )
    parser.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default="simplebgc",
        help="which driver and emulator (dji: slcan on a pty; mavlink: UDP on loopback)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_handler)
