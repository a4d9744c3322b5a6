"""What every gimbal driver shares: its operator-facing events, reconnect backoff, ordered off-loop writes."""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import AsyncIterator, Awaitable, Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

from lookout.errors import GimbalError
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.interface import GimbalEvent, Telemetry
from lookout.gimbal.streams import Fanout
from lookout.runtime.clock import Clock

log = logging.getLogger(__name__)
T = TypeVar("T")


class EventSink:
    """A driver's events: logged, published to every subscriber, repeated kinds rate-limited."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self._fanout: Fanout[GimbalEvent] = Fanout()
        self._last: dict[str, float] = {}

    def emit(self, kind: str, message: str, fatal: bool = False) -> None:
        """Say `message` now (call on the event loop's thread)."""
        log.log(logging.ERROR if fatal else logging.INFO, "%s", message)
        self._fanout.publish(GimbalEvent(self.clock.now(), kind, message, fatal))

    def emit_rate_limited(self, kind: str, message: str, every_s: float = 5.0) -> None:
        """Say `message` unless this kind was said less than `every_s` ago."""
        now = self.clock.now()
        if now - self._last.get(kind, -1e9) >= every_s:
            self._last[kind] = now
            self.emit(kind, message)

    def subscribe(self) -> AsyncIterator[GimbalEvent]:
        """Every event from now on, until close()."""
        return self._fanout.subscribe()

    def close(self) -> None:
        """End every subscription."""
        self._fanout.close()


class DriverStreams:
    """The Gimbal interface's stream half, the same in every driver: latest(), telemetry(), events()."""

    def __init__(self, clock: Clock) -> None:
        self._events = EventSink(clock)
        self._telemetry: Fanout[Telemetry] = Fanout()
        self._latest: Telemetry | None = None

    def latest(self) -> Telemetry | None:
        """The newest telemetry sample, or None before the first one."""
        return self._latest

    def telemetry(self) -> AsyncIterator[Telemetry]:
        """Every telemetry sample from now on."""
        return self._telemetry.subscribe()

    def events(self) -> AsyncIterator[GimbalEvent]:
        """Every operator-facing event from now on."""
        return self._events.subscribe()

    def _publish(self, sample: Telemetry) -> None:
        self._latest = sample
        self._telemetry.publish(sample)

    def _emit(self, kind: str, message: str, fatal: bool = False) -> None:
        self._events.emit(kind, message, fatal)

    def _close_streams(self) -> None:
        self._telemetry.close()
        self._events.close()


async def reconnect(
    connect: Callable[[], Awaitable[None]],
    config: DriverConfig,
    clock: Clock,
    address: str,
    closing: Callable[[], bool] = lambda: False,
) -> bool:
    """Call `connect` with backoff (reconnect_initial_s doubling to reconnect_max_s) until it succeeds;
    False when `closing()` turned true first."""
    delay = config.reconnect_initial_s
    while not closing():
        await clock.sleep(delay)
        if closing():
            break
        try:
            await connect()
        except (GimbalError, OSError) as exc:
            log.debug("reconnect to %s failed: %s", address, exc)
            delay = min(delay * 2.0, config.reconnect_max_s)
            continue
        return True
    return False


class OrderedWriter:
    """Runs blocking link calls on one worker thread, in the order they were submitted, off the event loop.

    `submit` does not wait (a control tick goes on at once) and refuses when `backlog` calls are still
    queued, so a stalled link drops frames rather than queueing stale ones; `run` waits for its call.
    """

    def __init__(self, name: str, backlog: int = 8) -> None:
        self.name = name
        self.backlog = backlog
        self.refused = 0  # submissions dropped because the worker was that far behind
        self._pool: ThreadPoolExecutor | None = None
        self._pending = 0
        self._lock = threading.Lock()

    def submit(self, fn: Callable[[], T]) -> Future[T] | None:
        """Queue `fn` after everything submitted before it; None when the backlog is full."""
        with self._lock:
            if self._pending >= self.backlog:
                self.refused += 1
                return None
            self._pending += 1
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=self.name)
        future = self._pool.submit(fn)
        future.add_done_callback(self._done)
        return future

    async def run(self, fn: Callable[[], T]) -> T:
        """Run `fn` on the worker after everything submitted before it, whatever the backlog."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=self.name)
        return await asyncio.get_running_loop().run_in_executor(self._pool, fn)

    def shutdown(self) -> None:
        """Let queued calls finish, then stop the worker (without waiting for it); a later call starts one."""
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def _done(self, _: Future[T]) -> None:
        with self._lock:
            self._pending -= 1
