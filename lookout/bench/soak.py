"""`lookout bench soak`: the whole loop for minutes while faults are injected on a schedule.

Looping real footage is the guide camera, the SimpleBGC emulator on a pty is driven through the real
driver (and its control process), speech from a looping WAV goes through the recogniser (it says
"lookout go" and "lookout again", which bring the script back to automatic after each fault). Every
`--every` seconds, once the board is turning, one fault is injected: the serial cable pulled and plugged
back, noise on the line, a camera stall, an inference stall, or a malformed script reloaded. The time to
zero speed is measured at the emulated board (its target speed on every axis).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import sys
import tempfile
import time
from array import array
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lookout.audio.microphone import SAMPLE_RATE, WavMicrophone
from lookout.audio.speaker import FakeSpeaker
from lookout.audio.synth import synthesise, write_wav
from lookout.bench.soak_faults import BoardProcess, StallingCamera, StallingDetector, write_malformed
from lookout.bench.soak_report import FaultRecord, fault_line, print_report, summarise
from lookout.camera.replay import FolderCamera
from lookout.cli.config import settings_from_args
from lookout.errors import ConfigError, ScriptError
from lookout.gimbal.driver_config import driver_config
from lookout.gimbal.simplebgc import SimpleBGCGimbal
from lookout.runtime.clock import MonotonicClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.lookout_state import DaemonOptions
from lookout.runtime.perception import load_detector, load_embedder
from lookout.script.loader import parse_script
from lookout.settings import Settings

KINDS = ("unplug", "noise", "camera_stall", "inference_stall", "bad_reload")
HOLD_S = {"unplug": 1.5, "noise": 1.0, "camera_stall": 2.0, "inference_stall": 2.5, "bad_reload": 1.0}
"""How long each fault lasts."""
NEEDS_ZERO = frozenset({"unplug", "noise", "camera_stall", "inference_stall"})
"""Faults that take control away: the board must come to zero speed. A refused reload must change nothing."""
LINK_FAULTS = frozenset({"unplug", "noise"})
STALLS = frozenset({"camera_stall", "inference_stall"})
"""Faults the daemon can only see as data that stops coming: it ramps the last controller output down to
zero within DaemonOptions.command_ttl_s of the last tracking result or camera frame."""
ZERO_BUDGET_S = 0.3
MOVING_DPS = 2.0
VOICE_WAIT_S = 15.0  # how long to wait for the WAV's "lookout go" before commanding automatic
RECOVER_S = 20.0
FOOTAGE = Path("tracking") / "otb" / "Skating1" / "img"
WALKER = (161.0, 187.0, 34.0, 84.0)
"""Skating1's skater on its first frame."""


def soak_script(steps: int = 40) -> dict[str, Any]:
    """Pans of alternately +30 and -30 degrees yaw, 1.6 s each: the board turns most of the time."""
    return {
        "lookout_script_version": 1,
        "name": "soak",
        "actors": [{"id": "walker", "kind": "person"}],
        "scripts": [{"id": "main", "steps": [
            {"behavior": {"type": "pan", "yaw_deg": 30.0 if i % 2 == 0 else -30.0, "speed_dps": 25.0},
             "until": {"type": "elapsed", "seconds": 1.6}}
            for i in range(steps)
        ]}],
    }  # fmt: skip


@dataclass(frozen=True, slots=True)
class SoakConfig:
    """What a soak runs: how long (or how many faults), how often, the footage and the daemon's options."""

    footage: Path
    minutes: float = 30.0
    faults: int | None = None
    every_s: float = 20.0
    first_fault_s: float = 10.0
    fps: float = 15.0
    seed: int = 0
    box: tuple[float, float, float, float] = WALKER
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(slots=True)
class _Run:
    cfg: SoakConfig
    lo: LookOut
    board: BoardProcess
    camera: StallingCamera
    detector: StallingDetector
    gimbal: SimpleBGCGimbal
    folder: Path
    results: array[float] = field(default_factory=lambda: array("d"))  # compact: RSS is measured
    heard_go: int = 0
    errors: list[str] = field(default_factory=list)
    events: int = 0


def _speech(folder: Path) -> Path:
    """About 10 s of audio: silence, "lookout go", silence, "lookout again", silence."""
    gap = np.zeros(int(2.5 * SAMPLE_RATE), np.int16)
    parts = [gap, synthesise("lookout go"), gap, synthesise("lookout again"), gap]
    return write_wav(folder / "speech.wav", np.concatenate(parts))


def _rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return None


async def _sample_rss(run: _Run, t0: float, into: list[tuple[float, float | None, float | None]]) -> None:
    while True:
        proc = run.gimbal.control.process
        into.append((time.perf_counter() - t0, _rss_mb(os.getpid()), _rss_mb(proc.pid) if proc else None))
        await asyncio.sleep(5.0)


async def _sample_lag(into: array[float], period_s: float = 0.05) -> None:
    while True:
        start = time.perf_counter()
        await asyncio.sleep(period_s)
        into.append(time.perf_counter() - start - period_s)


async def _read_events(run: _Run) -> None:
    async for event in run.lo.events():
        run.events += 1
        if event.text.startswith("heard lookout go"):
            run.heard_go += 1
        if " failed" in event.text and event.source != "script":
            run.errors.append(event.text)


async def _prepare(run: _Run) -> tuple[str, float]:
    """Wait until the script runs automatic with nothing held and the board turns; returns how automatic
    mode came back and the board's target speed then."""
    lo, start, how = run.lo, time.perf_counter(), "already"
    if lo.state.mode != "automatic":
        how = "voice"
    target = 0.0
    while time.perf_counter() - start < VOICE_WAIT_S + 15.0:
        if lo.state.mode != "automatic" and time.perf_counter() - start > VOICE_WAIT_S and how == "voice":
            lo.command("automatic")
            how = "command"
        target = (await run.board.ask("now"))[1]
        if lo.state.mode == "automatic" and not lo.state.holds and target >= MOVING_DPS:
            return how, target
        await asyncio.sleep(0.02)
    return how + ", board not turning", target


async def _recovered(run: _Run, since: float) -> float | None:
    """Seconds from `since` until nothing is held, telemetry is fresh and results and CONTROLs flow."""
    lo, results, controls = run.lo, len(run.results), await run.board.ask("controls")
    while time.perf_counter() - since < RECOVER_S:
        tel = lo.state.telemetry
        fresh = tel is not None and lo.clock.now() - tel.t < 0.5
        if (
            fresh
            and not lo.state.holds
            and run.gimbal.connected
            and len(run.results) > results
            and await run.board.ask("controls") > controls
        ):
            return time.perf_counter() - since
        await asyncio.sleep(0.02)
    return None


async def _inject(run: _Run, kind: str, index: int) -> tuple[float | None, float, str]:
    """Inject fault `kind`, hold it for HOLD_S, clear it; returns when the board saw it begin (link
    faults), when it cleared, and a note."""
    hold, note, began = HOLD_S[kind], "", None
    if kind == "unplug":
        began = await run.board.ask("unplug")
        await asyncio.sleep(hold)
        cleared = time.perf_counter()
        await run.board.ask("replug")
    elif kind == "noise":
        began = await run.board.ask("noise", hold)
        cleared = time.perf_counter()
    elif kind == "camera_stall":
        run.camera.stall()
        await asyncio.sleep(hold)
        cleared = time.perf_counter()
        run.camera.resume()
    elif kind == "inference_stall":
        run.detector.stall()
        await asyncio.sleep(hold)
        cleared = time.perf_counter()
        run.detector.resume()
    else:
        what, path = write_malformed(run.folder, index // len(KINDS), soak_script())
        name, mode = run.lo.script.name, run.lo.state.mode
        try:
            run.lo.reload_script(path)
            note = f"{what}: ACCEPTED"
        except ScriptError as exc:
            note = f"{what}: refused ({str(exc).splitlines()[0][:80]})"
        except Exception as exc:  # not refused cleanly: a defect the soak reports
            note = f"{what}: {type(exc).__name__} ({str(exc)[:80]})"
        if run.lo.script.name != name or run.lo.state.mode != mode:
            note += "; the running script changed"
        await asyncio.sleep(hold)
        cleared = time.perf_counter()
    return began, cleared, note


async def _fault(run: _Run, kind: str, index: int, t0: float) -> FaultRecord:
    how, before = await _prepare(run)
    start, board = time.perf_counter(), run.board
    record = FaultRecord(index, kind, start - t0, kind in NEEDS_ZERO, before, automatic_by=how)
    record.result_age_ms = (start - run.results[-1]) * 1e3 if run.results else None
    began, cleared, record.note = await _inject(run, kind, index)
    start = began or start
    await asyncio.sleep(0.01)  # the monitor's next sample
    zero = await board.ask("settled", start, cleared)
    first = await board.ask("first", start, cleared)
    stopped = await board.ask("first", zero if zero is not None else cleared, cleared, 1.0)
    record.zero_ms = None if zero is None else (zero - start) * 1e3
    record.first_zero_ms = None if first is None else (first - start) * 1e3
    record.stopped_ms = None if stopped is None else (stopped - start) * 1e3
    if first is not None:
        record.peak_after_zero_dps = await board.ask("peak", first, cleared)
    record.board_gap_ms = await board.ask("gap", start, zero if zero is not None else cleared) * 1e3
    if zero is not None and kind in LINK_FAULTS:
        # A frame that noise left whole is a real command: the board rightly obeys it; its own timeout
        # counts from the last one it took.
        heard = await board.ask("last_control", start, zero)
        record.after_last_control_ms = (zero - max(start, heard or start)) * 1e3
    if zero is not None and kind in STALLS:
        fresh = max((t for t in run.results if t <= zero), default=start)  # the daemon's last fresh data
        record.after_last_result_ms = (zero - fresh) * 1e3
    record.recovered_s = await _recovered(run, cleared)
    record.window = (start, cleared + (record.recovered_s or RECOVER_S))
    return record


async def _soak_loop(run: _Run, progress: Callable[[str], None]) -> dict[str, Any]:
    cfg, lo = run.cfg, run.lo
    rss: list[tuple[float, float | None, float | None]] = []
    lags: array[float] = array("d")
    faults: list[FaultRecord] = []
    async with lo:
        reader = asyncio.ensure_future(_read_events(run))
        await lo.enroll("walker", box=cfg.box, timeout_s=120.0)
        lo.command("automatic")
        t0 = time.perf_counter()
        samplers = [
            asyncio.ensure_future(_sample_rss(run, t0, rss)),
            asyncio.ensure_future(_sample_lag(lags)),
        ]
        next_at, index = t0 + cfg.first_fault_s, 0
        end = t0 + cfg.minutes * 60.0 if cfg.faults is None else float("inf")
        while cfg.faults is None or index < cfg.faults:
            await asyncio.sleep(max(0.0, min(next_at, end) - time.perf_counter()))
            if time.perf_counter() >= end:
                break
            kind = KINDS[index % len(KINDS)]
            record = await _fault(run, kind, index, t0)
            faults.append(record)
            progress(fault_line(record))
            next_at = t0 + record.at_s + cfg.every_s
            index += 1
        elapsed = time.perf_counter() - t0
        tasks = [
            {
                "name": t.name,
                "status": t.status,
                "restarts": t.restarts,
                "error": repr(t.error) if t.error else None,
            }
            for t in lo.supervisor.tasks
        ]
        safe_stop = lo.supervisor.safe_stop_reason
        for task in (*samplers, reader):
            task.cancel()
        await asyncio.gather(*samplers, reader, return_exceptions=True)
    control = run.gimbal.wire_stats.summary()
    ttl, windows = lo.options.command_ttl_s, [f.window for f in faults]
    gaps = [
        (a, b)
        for a, b in zip(run.results, run.results[1:], strict=False)
        if a >= t0 and b - a > ttl and not any(w0 <= b and a <= w1 for w0, w1 in windows)
    ]
    return summarise(
        config={**asdict(cfg), "footage": str(cfg.footage), "daemon": lo.options.model_dump()},
        faults=[asdict(f) for f in faults],
        tasks=tasks,
        safe_stop=safe_stop,
        errors=run.errors,
        rss=rss,
        lags=lags,
        results=run.results,
        control=control,
        elapsed_s=elapsed,
        heard_go=run.heard_go,
        events=run.events,
        budget_s=ZERO_BUDGET_S,
        ttl_gaps=len(gaps),
    )


async def soak(cfg: SoakConfig, settings: Settings, progress: Callable[[str], None]) -> dict[str, Any]:
    """Run the soak and return its summary (see `summarise`)."""
    if not cfg.footage.is_dir():
        raise ConfigError(f"soak footage {cfg.footage}: no such image folder (set --footage or LOOKOUT_DATA)")
    clock = MonotonicClock()
    with tempfile.TemporaryDirectory(prefix="lookout-soak-") as tmp:
        folder = Path(tmp)
        board = await asyncio.to_thread(BoardProcess, folder / "gimbal", cfg.seed)
        try:
            detector = StallingDetector(await asyncio.to_thread(load_detector, settings))
            embedder = detector.embedder(await asyncio.to_thread(load_embedder, settings, None))
            camera = StallingCamera(FolderCamera(cfg.footage, clock, cfg.fps, loop=True), clock)
            microphone = WavMicrophone(
                await asyncio.to_thread(_speech, folder), clock, realtime=True, loop=True
            )
            gimbal = SimpleBGCGimbal(board.path, driver_config(settings.gimbal), clock)
            results: array[float] = array("d")
            lo = LookOut(
                settings, parse_script(soak_script()), camera, gimbal, microphone, FakeSpeaker(), clock,
                detector, embedder=embedder, options=DaemonOptions(**cfg.options),
                on_frame=lambda *_: results.append(time.perf_counter()),
            )  # fmt: skip
            run = _Run(cfg, lo, board, camera, detector, gimbal, folder)
            run.results = results
            return await _soak_loop(run, progress)
        finally:
            await asyncio.to_thread(board.stop)


def _handler(args: argparse.Namespace) -> int:
    settings = settings_from_args(args)
    options: dict[str, Any] = {}
    if args.command_ttl_ms is not None:
        options["command_ttl_s"] = args.command_ttl_ms / 1000.0
    cfg = SoakConfig(
        footage=args.footage or settings.data / FOOTAGE,
        minutes=args.minutes,
        faults=args.faults,
        every_s=args.every,
        fps=args.fps,
        seed=args.seed,
        options=options,
    )
    result = asyncio.run(soak(cfg, settings, lambda line: print(line, file=sys.stderr, flush=True)))
    if args.out is not None:
        args.out.write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        print_report(result)
    return 0 if result["passed"] else 1


def register(subparsers: Any) -> None:
    """Add `lookout bench soak`."""
    p = subparsers.add_parser("soak", help="the whole loop for minutes with faults injected on a schedule")
    p.add_argument("--minutes", type=float, default=30.0, help="how long to inject faults")
    p.add_argument("--faults", type=int, default=None, help="stop after this many faults instead")
    p.add_argument("--every", type=float, default=20.0, help="seconds from one fault to the next")
    p.add_argument("--fps", type=float, default=15.0, help="guide camera rate of the looped footage")
    p.add_argument("--footage", type=Path, default=None, help="image folder to loop (default: Skating1)")
    p.add_argument("--seed", type=int, default=0, help="seeds the line noise and the emulator")
    p.add_argument("--command-ttl-ms", type=float, default=None, help="the daemon's command_ttl_s, in ms")
    p.add_argument("--out", type=Path, default=None, help="also write the JSON result here")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.set_defaults(func=_handler)
