"""Fan-out of samples or events to any number of async subscribers, dropping the oldest when one lags."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Fanout(Generic[T]):
    """Publish items from the event loop's thread; each subscriber iterates its own bounded queue."""

    def __init__(self, maxsize: int = 256) -> None:
        self.maxsize = maxsize
        self._queues: set[asyncio.Queue[T | None]] = set()
        self._closed = False

    def publish(self, item: T) -> None:
        """Hand `item` to every subscriber (a full queue loses its oldest item)."""
        for queue in self._queues:
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(item)

    def close(self) -> None:
        """End every subscription; later subscriptions end at once."""
        self._closed = True
        for queue in self._queues:
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(None)

    def subscribe(self) -> AsyncIterator[T]:
        """Every item published from now on, until close()."""
        queue: asyncio.Queue[T | None] = asyncio.Queue(self.maxsize)
        if self._closed:
            queue.put_nowait(None)
        self._queues.add(queue)
        return self._iterate(queue)

    async def _iterate(self, queue: asyncio.Queue[T | None]) -> AsyncIterator[T]:
        try:
            while True:
                item = await queue.get()
                if item is None:
                    return
                yield item
        finally:
            self._queues.discard(queue)
