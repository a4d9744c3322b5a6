"""Faults for `lookout bench soak`, injected at real seams: the board watched at the emulator, a guide camera
that stalls, a detector that stalls, line noise on the pty, and malformed script files."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import itertools
import multiprocessing
import os
import random
import threading
import time
from collections import deque
from collections.abc import AsyncIterator, Callable, Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lookout.camera.base import CameraFrame, GuideCamera
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.pty_server import PtyServer
from lookout.observations import Box, Detection
from lookout.runtime.clock import Clock
from lookout.vision.base import Detector, Embedder, Frame

Sample = tuple[float, float, float, int]
"""(perf_counter time, largest |target speed| of any axis, largest |actual speed| (deg/s), CONTROLs taken)."""


class BoardMonitor:
    """Samples the emulated board's target and actual axis speeds every `period_s` from its own thread."""

    def __init__(self, server: PtyServer[Emulator], period_s: float = 0.002, keep_s: float = 120.0) -> None:
        self.server = server
        self.period_s = period_s
        self.samples: deque[Sample] = deque(maxlen=round(keep_s / period_s))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="soak-board-monitor", daemon=True)

    def start(self) -> None:
        """Start sampling."""
        self._thread.start()

    def stop(self) -> None:
        """Stop sampling."""
        self._stop.set()
        self._thread.join(timeout=2.0)

    def now(self) -> Sample:
        """The newest sample."""
        return self.samples[-1] if self.samples else (time.perf_counter(), 0.0, 0.0, 0)

    def controls(self) -> int:
        """CONTROL frames the board has taken so far."""
        with self.server.lock:
            return self.server.emulator.stats.controls

    def first(self, since: float, until: float, actual_below: float | None = None) -> float | None:
        """The first sample time in [since, until] with every target speed zero (or, given `actual_below`,
        every actual speed below it)."""
        for t, target, actual, _ in list(self.samples):
            if since <= t <= until and (target == 0.0 if actual_below is None else actual < actual_below):
                return t
        return None

    def settled(self, since: float, until: float) -> float | None:
        """When every target speed came to zero for good in [since, until]: the start of the zero run that
        lasts to `until` (None when the board still turned at the end)."""
        start: float | None = None
        for t, target, _, _ in list(self.samples):
            if since <= t <= until:
                start = (start if start is not None else t) if target == 0.0 else None
        return start

    def last_control(self, since: float, until: float) -> float | None:
        """When the board last took a CONTROL in [since, until] (the sample that first counted it)."""
        last, count = None, None
        for t, _, _, controls in list(self.samples):
            if t > until:
                break
            if since <= t and count is not None and controls > count:
                last = t
            count = controls
        return last

    def largest_gap(self, since: float, until: float) -> float:
        """The longest time between two samples in [since, until]: how long the board process was
        not running at all (a starved emulator steps late, so its timeout shows late too)."""
        times = [s[0] for s in list(self.samples) if since <= s[0] <= until]
        return max((b - a for a, b in itertools.pairwise(times)), default=0.0)

    def peak_target(self, since: float, until: float) -> float:
        """The largest |target speed| sampled in [since, until]."""
        return max((s[1] for s in list(self.samples) if since <= s[0] <= until), default=0.0)

    def _run(self) -> None:
        while not self._stop.is_set():
            with self.server.lock:
                self.server.service()  # the board's state now, even if its serving thread is starved
                emulator = self.server.emulator
                target = max(abs(v) for v in emulator.target_speeds)
                actual = max(abs(v) for v in emulator.joint_speeds)
                controls = emulator.stats.controls
            self.samples.append((time.perf_counter(), target, actual, controls))
            time.sleep(self.period_s)


class StallingCamera:
    """A guide camera whose frames stop while stalled (a hung USB camera); frames due meanwhile are lost."""

    def __init__(self, camera: GuideCamera, clock: Clock) -> None:
        self.camera = camera
        self.name = camera.name
        self.fps = getattr(camera, "fps", None)
        self._clock = clock
        self._flowing = asyncio.Event()
        self._flowing.set()
        self._resumed_t = -float("inf")

    def stall(self) -> None:
        """Stop delivering frames."""
        self._flowing.clear()

    def resume(self) -> None:
        """Deliver frames again, from those due from now on."""
        self._resumed_t = self._clock.now()
        self._flowing.set()

    async def frames(self) -> AsyncIterator[CameraFrame]:
        """The camera's frames, none while stalled."""
        async for frame in self.camera.frames():
            if not self._flowing.is_set():
                await self._flowing.wait()
            if frame.t < self._resumed_t:
                continue  # due during the stall
            yield frame


class StallingDetector:
    """The real detector; while stalled, each detection blocks in its executor thread (a hung inference),
    the one running when the stall began included: a hung inference returns nothing. `embedder()` wraps
    the appearance embedder's network in the same stall."""

    def __init__(self, detector: Detector) -> None:
        self.detector = detector
        self._flowing = threading.Event()
        self._flowing.set()

    def embedder(self, embedder: Embedder) -> Embedder:
        """`embedder`, stalled with this detector."""
        return _StallingEmbedder(embedder, self._flowing)

    def stall(self) -> None:
        """Block every detection from now on."""
        self._flowing.clear()

    def resume(self) -> None:
        """Let detections run again."""
        self._flowing.set()

    def detect(self, frame: Frame, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        """The detector's detections, once not stalled."""
        self._flowing.wait()
        found: list[Detection] = self.detector.detect(frame, rois, full_frame=full_frame)  # type: ignore[call-arg]
        self._flowing.wait()  # it hung while this detection ran: its result does not come either
        return found

    def __getattr__(self, name: str) -> Any:
        return getattr(self.detector, name)


class _StallingEmbedder:
    """The real embedder, blocked (the embedding running included) while `flowing` is clear."""

    def __init__(self, embedder: Embedder, flowing: threading.Event) -> None:
        self.embedder = embedder
        self._flowing = flowing

    def embed(self, frame: Frame, boxes: Sequence[Box]) -> npt.NDArray[np.float32]:
        """The embedder's rows, once not stalled."""
        self._flowing.wait()
        rows = self.embedder.embed(frame, boxes)
        self._flowing.wait()
        return rows

    def __getattr__(self, name: str) -> Any:
        return getattr(self.embedder, name)


def line_noise(
    server: PtyServer[Emulator], seconds: float, rng: random.Random, corrupt_rate: float = 0.3
) -> float:
    """For `seconds` (blocking): the board's line corrupts bytes both ways at `corrupt_rate`, and bursts of
    random bytes with fake frame headers reach the host every 50 ms; returns when the corruption began
    (perf_counter)."""
    with server.lock:
        began = time.perf_counter()
        clean = server.emulator.config
        server.emulator.config = dataclasses.replace(clean, corrupt_rate=corrupt_rate)
    try:
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            burst = bytearray(rng.randbytes(rng.randrange(8, 96)))
            for _ in range(rng.randrange(1, 4)):  # '$' and '>' start v2 and v1 frames: make the parser wait
                at = rng.randrange(len(burst))
                burst[at : at + 1] = rng.choice((b"$", b">"))
            server.inject(bytes(burst))
            time.sleep(0.05)
    finally:
        with server.lock:
            server.emulator.config = clean
    return began


def _board_main(conn: Connection, link: str, seed: int) -> None:
    with contextlib.suppress(OSError):  # the board is hardware: not niced with the benchmark (if allowed)
        os.setpriority(os.PRIO_PROCESS, 0, 0)
    server = PtyServer(Emulator(EmulatorConfig(seed=seed)), link=Path(link))
    server.start()
    monitor = BoardMonitor(server)
    monitor.start()
    rng = random.Random(seed)

    def unplug() -> float:
        # Timed once the board holds its line: bytes it took before that were on the wire before the pull.
        with server.lock:
            began = time.perf_counter()
            server.unplug()
        return began

    calls: dict[str, Callable[..., Any]] = {  # faults answer when they began, on the board's side
        "unplug": unplug,
        "replug": server.replug,
        "noise": lambda seconds: line_noise(server, seconds, rng),
        "now": monitor.now,
        "first": monitor.first,
        "settled": monitor.settled,
        "peak": monitor.peak_target,
        "last_control": monitor.last_control,
        "gap": monitor.largest_gap,
        "controls": monitor.controls,
    }
    conn.send(server.path)
    try:
        while True:
            name, args = conn.recv()
            if name == "stop":
                break
            conn.send(calls[name](*args))
    except EOFError:
        pass  # the soak went away
    finally:
        monitor.stop()
        server.stop()


class BoardProcess:
    """The emulated board on its pty in a process of its own (a board is its own device: the daemon's
    threads must not delay it), with its monitor; faults and questions go to it over a pipe."""

    def __init__(self, link: Path, seed: int = 0) -> None:
        context = multiprocessing.get_context("spawn")
        self._conn, child = context.Pipe()
        self._proc = context.Process(target=_board_main, args=(child, str(link), seed), daemon=True)
        self._proc.start()
        child.close()
        self.path: str = self._conn.recv()
        self._lock = threading.Lock()

    def call(self, name: str, *args: Any) -> Any:
        """Run `name` in the board process and return its answer (blocking)."""
        with self._lock:
            self._conn.send((name, args))
            return self._conn.recv()

    async def ask(self, name: str, *args: Any) -> Any:
        """`call` off the event loop."""
        return await asyncio.to_thread(self.call, name, *args)

    def stop(self) -> None:
        """End the board process."""
        with self._lock, contextlib.suppress(OSError):
            self._conn.send(("stop", ()))
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        self._conn.close()


def malformed_scripts(good: dict[str, Any]) -> list[tuple[str, str]]:
    """(what is wrong, file text) for malformed variants of the script file `good`."""
    import json

    text = json.dumps(good)
    wrong_type = dict(good, actors=[{"id": "walker", "kind": 7}])
    unknown_actor = json.loads(text)
    unknown_actor["scripts"][0]["steps"][0]["behavior"] = {
        "type": "frame", "targets": [{"actor": "nobody", "at": [0.5, 0.5]}]
    }  # fmt: skip
    return [
        ("truncated JSON", text[: len(text) // 2]),
        ("a field of the wrong type", json.dumps(wrong_type)),
        ("an undeclared actor", json.dumps(unknown_actor)),
        (
            "nesting 2,000 levels deep",
            json.dumps(dict(good, extra="X")).replace('"X"', "[" * 2000 + "]" * 2000),
        ),
        ("not a script at all", "\x00\xff binary"),
    ]


def write_malformed(folder: Path, index: int, good: dict[str, Any]) -> tuple[str, Path]:
    """The index-th malformed variant written to a file in `folder`: (what is wrong, path)."""
    variants = malformed_scripts(good)
    what, text = variants[index % len(variants)]
    path = folder / f"malformed-{index % len(variants)}.json"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    return what, path
