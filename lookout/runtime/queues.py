"""Channels between runtime tasks: latest-value-wins for frames, FIFO for events; closeable, iterable."""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import AsyncIterator
from typing import Generic, TypeVar

from lookout.errors import ChannelClosedError

T = TypeVar("T")


class _Channel(Generic[T]):
    """Shared machinery: a deque of items, a closed flag and wake-ups for waiting getters and putters."""

    def __init__(self) -> None:
        self._items: deque[T] = deque()
        self._closed = False
        self._readable = asyncio.Event()
        self._writable = asyncio.Event()
        self._writable.set()

    @property
    def closed(self) -> bool:
        """True once `close` has been called."""
        return self._closed

    def __len__(self) -> int:
        return len(self._items)

    def close(self) -> None:
        """Refuse new items; getters drain what is left, then the iteration ends."""
        self._closed = True
        self._readable.set()
        self._writable.set()

    def get_nowait(self) -> T | None:
        """The next item, or None when none is waiting."""
        if not self._items:
            return None
        item = self._items.popleft()
        self._after_get()
        return item

    async def get(self) -> T:
        """The next item; raises ChannelClosedError once the channel is closed and drained."""
        while not self._items:
            if self._closed:
                raise ChannelClosedError("channel closed")
            self._readable.clear()
            await self._readable.wait()
        item = self._items.popleft()
        self._after_get()
        return item

    def __aiter__(self) -> AsyncIterator[T]:
        return self._iterate()

    async def _iterate(self) -> AsyncIterator[T]:
        while True:
            try:
                item = await self.get()
            except ChannelClosedError:
                return
            yield item

    def _append(self, item: T) -> None:
        if self._closed:
            raise ChannelClosedError("put into a closed channel")
        self._items.append(item)
        self._readable.set()

    def _after_get(self) -> None:
        if not self._items:
            self._readable.clear()
        self._writable.set()


class LatestChannel(_Channel[T]):
    """Holds at most `capacity` items; a put never waits and drops the oldest item, counting drops."""

    def __init__(self, capacity: int = 1) -> None:
        if capacity < 1:
            raise ValueError(f"LatestChannel capacity must be at least 1, got {capacity}")
        super().__init__()
        self.capacity = capacity
        self.dropped = 0

    def put(self, item: T) -> None:
        """Add `item`, dropping the oldest waiting item when full."""
        if not self._closed and len(self._items) >= self.capacity:
            self._items.popleft()
            self.dropped += 1
        self._append(item)


class FifoChannel(_Channel[T]):
    """An ordinary first-in first-out channel; bounded when `maxsize` > 0, where `put` waits for room."""

    def __init__(self, maxsize: int = 0) -> None:
        if maxsize < 0:
            raise ValueError(f"FifoChannel maxsize must not be negative, got {maxsize}")
        super().__init__()
        self.maxsize = maxsize

    def full(self) -> bool:
        """True when bounded and holding `maxsize` items."""
        return self.maxsize > 0 and len(self._items) >= self.maxsize

    def put_nowait(self, item: T) -> None:
        """Add `item` now; raises asyncio.QueueFull when the channel is full."""
        if self.full() and not self._closed:
            raise asyncio.QueueFull
        self._append(item)

    async def put(self, item: T) -> None:
        """Add `item`, waiting for room when full; raises ChannelClosedError when closed."""
        while self.full() and not self._closed:
            self._writable.clear()
            await self._writable.wait()
        self._append(item)
