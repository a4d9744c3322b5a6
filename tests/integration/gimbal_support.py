"""What the gimbal driver tests share: hold a speed for a while, wait for a condition or an event."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable
from typing import Protocol

from lookout.gimbal.interface import GimbalEvent, SpeedCommand


class _Speeds(Protocol):
    def set_speed(self, command: SpeedCommand) -> None: ...


async def hold(
    gimbal: _Speeds,
    command: SpeedCommand,
    seconds: float,
    then_stop: bool = False,
    each: Callable[[int], None] | None = None,
) -> None:
    """Request `command` every 20 ms for `seconds` (as a controller would), calling `each(i)` after the
    i-th request (e.g. to inject noise), then zero if `then_stop`."""
    loop = asyncio.get_running_loop()
    end = loop.time() + seconds
    i = 0
    while loop.time() < end:
        gimbal.set_speed(command)
        if each is not None:
            each(i)
        i += 1
        await asyncio.sleep(0.02)
    if then_stop:
        gimbal.set_speed(SpeedCommand())


async def eventually(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """True as soon as `predicate` holds, False if it still does not after `timeout_s`."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while loop.time() < end:
        if predicate():
            return True
        await asyncio.sleep(0.02)
    return predicate()


async def next_event(events: AsyncIterator[GimbalEvent], kind: str, timeout_s: float) -> GimbalEvent:
    """The next event of `kind` (TimeoutError after `timeout_s`)."""

    async def find() -> GimbalEvent:
        async for event in events:
            if event.kind == kind:
                return event
        raise AssertionError(f"event stream ended before {kind!r}")

    return await asyncio.wait_for(find(), timeout_s)


class _Injects(Protocol):
    def inject(self, data: bytes) -> None: ...


def noise_injector(server: _Injects, noise: list[bytes]) -> Callable[[int], None]:
    """For `hold(each=...)`: put the i-th noise (cycling) on the server's line toward the host."""
    return lambda i: server.inject(noise[i % len(noise)])
