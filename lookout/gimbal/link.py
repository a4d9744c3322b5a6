"""What every gimbal driver shares: its operator-facing events, reconnect backoff, ordered off-loop writes."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Awaitable, Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from lookout.errors import GimbalError
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.interface import GimbalEvent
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

    A call still queued when its awaiting task is cancelled is dropped; one already running finishes, so
    a later zero-then-release always goes out after it.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._pool: ThreadPoolExecutor | None = None

    async def run(self, fn: Callable[[], T]) -> T:
        """Run `fn` on the worker after everything submitted before it."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=self.name)
        return await asyncio.get_running_loop().run_in_executor(self._pool, fn)

    def shutdown(self) -> None:
        """Let queued calls finish, then stop the worker (without waiting for it); run() starts a new one."""
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None
