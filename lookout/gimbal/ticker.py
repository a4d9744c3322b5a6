"""Fixed-rate tick runners for the control loop (dedicated thread or asyncio task) and their timing stats."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import threading
import time
from collections.abc import Callable, Iterable

import numpy as np
import numpy.typing as npt

log = logging.getLogger(__name__)


class TickStats:
    """Timestamps (perf_counter) of the last `keep` ticks, summarised as period figures.

    The timestamps live in a ring allocated and touched up front (8 bytes a tick), so a long run
    does not grow the process's memory as ticks are recorded.
    """

    def __init__(self, period_s: float, keep: int = 200_000) -> None:
        self.period_s = period_s
        self._ring = np.full(keep, np.nan)
        self._count = 0  # ticks recorded so far; the newest is at (count - 1) % keep
        self.skipped = 0  # deadlines the runner gave up on because it was more than a period late

    def record(self, t: float) -> None:
        """One tick happened at perf_counter time `t`."""
        self._ring[self._count % self._ring.size] = t
        self._count += 1

    def extend(self, times: Iterable[float]) -> None:
        """Ticks that happened at these perf_counter times, oldest first."""
        for t in times:
            self.record(t)

    @property
    def times(self) -> npt.NDArray[np.float64]:
        """The kept tick times, oldest first (a copy)."""
        keep = self._ring.size
        if self._count <= keep:
            return self._ring[: self._count].copy()
        start = self._count % keep
        return np.concatenate((self._ring[start:], self._ring[:start]))

    def summary(self, since: float = -np.inf, until: float = np.inf) -> dict[str, float | int]:
        """period_mean_ms, period_p99_abs_error_ms, period_max_abs_error_ms, missed_ticks, ticks."""
        t = self.times
        t = t[(t >= since) & (t <= until)]
        if t.size < 2:
            return {"ticks": int(t.size), "missed_ticks": 0}
        periods = np.diff(t)
        error = np.abs(periods - self.period_s)
        missed = np.maximum(np.rint(periods / self.period_s) - 1.0, 0.0)
        return {
            "ticks": int(t.size),
            "period_target_ms": self.period_s * 1e3,
            "period_mean_ms": float(periods.mean() * 1e3),
            "period_p99_abs_error_ms": float(np.percentile(error, 99) * 1e3),
            "period_max_abs_error_ms": float(error.max() * 1e3),
            "missed_ticks": int(missed.sum()),
        }


class ThreadTicker:
    """Calls `fn` every `period_s` from its own thread: sleep until `spin_s` before the deadline, then spin.

    Deadlines are absolute (no drift); a tick more than one period late skips the deadlines it
    missed rather than bursting to catch up.
    """

    def __init__(
        self,
        period_s: float,
        fn: Callable[[], bool],
        spin_s: float = 0.001,
        name: str = "tick",
        rt_priority: int | None = None,
    ) -> None:
        self.period_s = period_s
        self.rt_priority = rt_priority
        self.realtime = False  # whether the thread got SCHED_FIFO
        self.fn = fn
        self.spin_s = spin_s
        self.stats = TickStats(period_s)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        """Start ticking."""
        self._thread.start()

    def stop(self) -> None:
        """Stop ticking and wait for the thread to end."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        if self.rt_priority is not None:
            self.realtime = set_realtime(self.rt_priority)
        run_ticks(self.period_s, self.fn, self.spin_s, self.stats, self._stop.is_set)


def set_realtime(priority: int) -> bool:
    """Ask for SCHED_FIFO at `priority` for the calling thread; False (and a warning) when refused."""
    try:  # pid 0 = this thread on Linux; needs root, CAP_SYS_NICE or an rtprio limit
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return True
    except (OSError, AttributeError) as exc:
        log.warning("control loop runs without real-time priority (%s): expect jitter under load", exc)
        return False


def run_ticks(
    period: float, fn: Callable[[], bool], spin_s: float, stats: TickStats | None, stopped: Callable[[], bool]
) -> None:
    """Call `fn` on absolute deadlines until it returns False or `stopped()`; late ticks skip deadlines."""
    deadline = time.perf_counter() + period
    while not stopped():
        remaining = deadline - time.perf_counter()
        if remaining > spin_s:
            # time.sleep, not Event.wait: one GIL hand-back on waking instead of several.
            time.sleep(remaining - spin_s)
        while time.perf_counter() < deadline:
            pass
        if stats is not None:
            stats.record(time.perf_counter())
        if not fn():
            return
        deadline += period
        late = time.perf_counter() - deadline
        if late > 0:
            skip = int(late // period) + 1
            if stats is not None:
                stats.skipped += skip
            deadline += skip * period


class AsyncTicker:
    """Calls `fn` every `period_s` from an asyncio task on the running loop, on absolute deadlines."""

    def __init__(self, period_s: float, fn: Callable[[], bool]) -> None:
        self.period_s = period_s
        self.fn = fn
        self.stats = TickStats(period_s)
        self._task: asyncio.Task[None] | None = None

    def start(self) -> None:
        """Start ticking on the running loop."""
        self._task = asyncio.get_running_loop().create_task(self._run(), name="gimbal-control")

    async def stop_async(self) -> None:
        """Stop ticking and wait for the task to end."""
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        period = self.period_s
        deadline = loop.time() + period
        while True:
            await asyncio.sleep(max(0.0, deadline - loop.time()))
            self.stats.record(time.perf_counter())
            if not self.fn():
                return
            deadline += period
            late = loop.time() - deadline
            if late > 0:
                skip = int(late // period) + 1
                self.stats.skipped += skip
                deadline += skip * period
