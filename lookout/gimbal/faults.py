"""Process faults against the fail-safe: a host driving the gimbal in its own process, killed or stopped.

`python -m lookout.gimbal.faults PORT --loop LOOP` is that host: it opens the SimpleBGC driver,
turns yaw at a steady speed and prints one JSON line per driver event. `measure` starts it against a
`PtyServer`, injects one fault and reads, on the emulator's clock, how long the board kept driving.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lookout.errors import GimbalError
from lookout.gimbal.commands import Control
from lookout.gimbal.emulator import Emulator
from lookout.gimbal.pty_server import PtyServer

FAULTS: dict[str, str] = {
    "host_kill": "host process killed (SIGKILL)",
    "host_stop": "host process stopped (SIGSTOP)",
    "control_kill": "control process killed (SIGKILL)",
    "control_stop": "control process stopped (SIGSTOP)",
    "both_kill": "host and control process both stopped, then killed",
    "both_stop": "host and control process both stopped (SIGSTOP)",
}
"""Every fault `measure` injects; the control_* and both_* faults need the process loop."""


@dataclass(slots=True)
class FaultResult:
    """What the board saw after one fault; times in seconds from the fault, on the emulator's clock."""

    fault: str
    loop: str
    driven_s: float  # until the board's last nonzero commanded speed (negative: it had stopped before)
    turning_s: float  # until no axis turned faster than Emulator.TURNING_DPS any more
    released: bool  # the last CONTROL the board got was NO_CONTROL
    board_trips: int  # times the board's own CONTROL timeout stopped it after the fault
    events: list[dict[str, Any]] = field(default_factory=list)  # what the host reported after the fault

    def kinds(self) -> list[str]:
        """The kinds of the reported events, in order."""
        return [str(e["kind"]) for e in self.events]


class DrivingHost:
    """The host program in a subprocess; its JSON lines are collected by a reader thread."""

    def __init__(self, port: str, loop: str, yaw_dps: float = 30.0) -> None:
        root = str(Path(__file__).resolve().parents[2])
        env = dict(
            os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        )
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "lookout.gimbal.faults", port, "--loop", loop, "--yaw", str(yaw_dps)],
            stdout=subprocess.PIPE,
            env=env,
        )
        self.lines: list[dict[str, Any]] = []
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, name="fault-host-reader", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for raw in self.proc.stdout:
            with contextlib.suppress(ValueError):
                line = json.loads(raw)
                with self._changed:
                    self.lines.append(line)
                    self._changed.notify_all()
        with self._changed:
            self.lines.append({"kind": "exited"})
            self._changed.notify_all()

    def wait_for(self, predicate: Callable[[list[dict[str, Any]]], bool], timeout_s: float) -> bool:
        """Wait until `predicate(lines)` holds; False after `timeout_s`."""
        with self._changed:
            return self._changed.wait_for(lambda: predicate(self.lines), timeout_s)

    def control_pid(self, timeout_s: float = 30.0) -> int | None:
        """Wait for the host to be driving; its control process's id (None for the thread loops)."""
        if not self.wait_for(
            lambda lines: any("ready" in x or x.get("kind") == "exited" for x in lines), timeout_s
        ):
            raise GimbalError("the fault host did not start")
        ready = [x for x in self.lines if "ready" in x]
        if not ready:
            raise GimbalError(f"the fault host exited: {self.lines}")
        pid = ready[0]["ready"]
        return int(pid) if pid else None

    def close(self) -> None:
        """Kill the host (and leave no stopped process behind)."""
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.proc.pid, signal.SIGCONT)
        self.proc.kill()
        self.proc.wait()
        self._reader.join(2.0)


def _signal(pids: list[int], sig: signal.Signals) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, sig)


def inject(fault: str, host: int, control: int | None) -> None:
    """Inject `fault` into the host process `host` and its control process `control`."""
    if fault not in FAULTS:
        raise ValueError(f"unknown fault {fault!r}; one of {', '.join(FAULTS)}")
    if control is None and not fault.startswith("host"):
        raise ValueError(f"fault {fault!r} needs a control process (the process loop)")
    targets: dict[str, list[int | None]] = {"host": [host], "control": [control], "both": [host, control]}
    pids = [p for p in targets[fault.split("_")[0]] if p is not None]
    if fault.endswith("_kill") and len(pids) == 2:
        _signal(pids, signal.SIGSTOP)  # neither may act on the other's death: only the board is left
    _signal(pids, signal.SIGKILL if fault.endswith("_kill") else signal.SIGSTOP)


def measure(
    server: PtyServer[Emulator], loop: str, fault: str, settle_s: float = 0.8, report_s: float = 5.0
) -> FaultResult:
    """Drive yaw from a host subprocess on `loop`, inject `fault`, and measure how the board stopped."""
    host = DrivingHost(server.path, loop)
    try:
        control = host.control_pid()
        emu = server.emulator
        end = time.monotonic() + 10.0
        while time.monotonic() < end:  # wait until the board turns yaw under the host's requests
            with server.lock:
                if emu.axes[2].cmd_speed > 20.0 and emu.joint_speeds[2] > 20.0:
                    trips = emu.stats.watchdog_trips
                    seen = len(host.lines)
                    t_fault = time.perf_counter()
                    inject(fault, host.proc.pid, control)
                    break
            time.sleep(0.01)
        else:
            raise GimbalError(f"the gimbal never turned under the fault host: {host.lines}")
        time.sleep(settle_s)
        with server.lock:
            server.service()  # up to now, whether or not the serving thread got the CPU lately
            at = server.emulator_time(t_fault)
            controls = emu.controls()
            result = FaultResult(
                fault,
                loop,
                emu.driven_until - at,
                emu.turning_until - at,
                bool(controls) and controls[-1] == Control.release(),
                emu.stats.watchdog_trips - trips,
            )
        if fault.endswith("_stop"):  # let the stopped processes go on and say what they noticed
            _signal([p for p in (host.proc.pid, control) if p is not None], signal.SIGCONT)
            host.wait_for(
                lambda lines: any(x.get("kind") in ("host_stalled", "fatal") for x in lines[seen:]), report_s
            )
        elif fault.startswith("control"):
            host.wait_for(lambda lines: any(x.get("kind") == "fatal" for x in lines[seen:]), report_s)
        result.events = [x for x in host.lines[seen:] if "kind" in x]
        return result
    finally:
        host.close()
        if control is not None:
            _signal([control], signal.SIGCONT)
            _signal([control], signal.SIGKILL)


async def _drive(port: str, loop: str, yaw_dps: float) -> None:
    from lookout.gimbal.driver_config import DriverConfig
    from lookout.gimbal.interface import SpeedCommand
    from lookout.gimbal.simplebgc import SimpleBGCGimbal

    gimbal = SimpleBGCGimbal(port, DriverConfig(loop=loop))  # type: ignore[arg-type]
    events = gimbal.events()
    await gimbal.open()

    def say(line: dict[str, Any]) -> None:
        sys.stdout.write(json.dumps(line) + "\n")
        sys.stdout.flush()

    async def report() -> None:
        async for event in events:
            say({"kind": event.kind, "message": event.message, "fatal": event.fatal})

    reporter = asyncio.create_task(report())
    process = gimbal.control.process
    say({"ready": process.pid if process is not None else None})
    try:
        while True:
            gimbal.set_speed(SpeedCommand(yaw_dps=yaw_dps))
            await asyncio.sleep(0.02)
    finally:
        reporter.cancel()
        await gimbal.close()


def main(argv: list[str] | None = None) -> None:
    """The fault host: drive yaw on PORT until killed."""
    parser = argparse.ArgumentParser(prog="python -m lookout.gimbal.faults")
    parser.add_argument("port")
    parser.add_argument("--loop", default="process", choices=("process", "thread", "asyncio"))
    parser.add_argument("--yaw", type=float, default=30.0)
    args = parser.parse_args(argv)
    asyncio.run(_drive(args.port, args.loop, args.yaw))


if __name__ == "__main__":
    main()
