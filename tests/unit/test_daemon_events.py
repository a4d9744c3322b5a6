"""LookOut.events(): a reader that stops leaves nothing registered; a lagging reader holds a bounded queue."""

from __future__ import annotations

import asyncio
import gc

from lookout.runtime.clock import FakeClock
from lookout.runtime.events import OperatorEvent
from lookout.runtime.state import SharedState
from tests.unit.test_daemon_loop import _lookout


def _emit(state: SharedState, n: int) -> None:
    for i in range(n):
        state.emit(OperatorEvent(t=float(i), text=f"event {i}"))


async def test_a_reader_that_stops_reading_is_unsubscribed() -> None:
    lo, *_ = _lookout(FakeClock())
    before = lo.shared.subscribers
    events = lo.events()
    assert lo.shared.subscribers == before + 1
    lo.say("info", "first", "test")
    async for event in events:
        assert event.text == "first"
        break
    await events.aclose()  # type: ignore[attr-defined]
    assert lo.shared.subscribers == before
    _emit(lo.shared, 100_000)
    assert lo.shared.subscribers == before


async def test_a_cancelled_or_dropped_reader_is_unsubscribed() -> None:
    lo, *_ = _lookout(FakeClock())
    before = lo.shared.subscribers

    async def read() -> None:
        async for _ in lo.events():
            pass

    reader = asyncio.ensure_future(read())
    await asyncio.sleep(0)
    assert lo.shared.subscribers == before + 1
    reader.cancel()
    await asyncio.gather(reader, return_exceptions=True)
    assert lo.shared.subscribers == before

    events = lo.events()
    lo.say("info", "one", "test")
    assert (await anext(events)).text == "one"
    del events  # left without aclose: the event loop's finaliser closes it
    gc.collect()
    for _ in range(3):
        await asyncio.sleep(0)
    assert lo.shared.subscribers == before


async def test_a_reader_that_lags_keeps_only_the_newest_events() -> None:
    state = SharedState(subscriber_queue=1000)
    channel = state.subscribe()
    _emit(state, 100_000)
    assert len(channel) == 1000
    assert channel.dropped == 99_000
    state.close()
    texts = [e.text async for e in channel]
    assert texts[0] == "event 99000"
    assert texts[-1] == "event 99999"
