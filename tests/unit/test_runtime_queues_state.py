"""Runtime channels (latest-wins, FIFO) and the shared state with its change notification."""

from __future__ import annotations

import asyncio

import pytest

from lookout.errors import ChannelClosedError, ConfigError
from lookout.gimbal.interface import Telemetry
from lookout.runtime.events import OperatorEvent
from lookout.runtime.queues import FifoChannel, LatestChannel
from lookout.runtime.state import SharedState


async def test_latest_channel_drops_the_oldest_and_counts_drops() -> None:
    ch: LatestChannel[int] = LatestChannel(capacity=2)
    for i in range(5):
        ch.put(i)
    assert ch.dropped == 3
    assert [await ch.get(), await ch.get()] == [3, 4]
    assert ch.get_nowait() is None


async def test_latest_channel_wakes_a_waiting_reader_and_ends_iteration_on_close() -> None:
    ch: LatestChannel[str] = LatestChannel()
    got: list[str] = []

    async def read() -> None:
        async for item in ch:
            got.append(item)

    reader = asyncio.ensure_future(read())
    await asyncio.sleep(0)
    ch.put("frame-1")
    await asyncio.sleep(0)
    ch.put("frame-2")
    ch.close()
    await reader
    assert got == ["frame-1", "frame-2"]
    with pytest.raises(ChannelClosedError):
        ch.put("late")
    with pytest.raises(ChannelClosedError):
        await ch.get()
    with pytest.raises(ValueError, match="capacity"):
        LatestChannel(capacity=0)


async def test_fifo_channel_keeps_order_and_bounded_put_waits_for_room() -> None:
    ch: FifoChannel[int] = FifoChannel(maxsize=2)
    await ch.put(1)
    ch.put_nowait(2)
    assert ch.full()
    with pytest.raises(asyncio.QueueFull):
        ch.put_nowait(3)
    putter = asyncio.ensure_future(ch.put(3))
    await asyncio.sleep(0)
    assert not putter.done()
    assert await ch.get() == 1
    await putter
    ch.close()
    assert [item async for item in ch] == [2, 3]


async def test_put_waiting_on_a_full_channel_fails_when_it_closes() -> None:
    ch: FifoChannel[int] = FifoChannel(maxsize=1)
    ch.put_nowait(1)
    putter = asyncio.ensure_future(ch.put(2))
    await asyncio.sleep(0)
    ch.close()
    with pytest.raises(ChannelClosedError):
        await putter


async def test_shared_state_validates_script_changes() -> None:
    state = SharedState()
    state.update_script(mode="automatic", script_id="main", step=2)
    assert (state.script.mode, state.script.script_id, state.script.step) == ("automatic", "main", 2)
    with pytest.raises(ConfigError, match="step"):
        state.update_script(step=-1)
    with pytest.raises(ConfigError, match="mode"):
        state.update_script(mode="dancing")
    with pytest.raises(ConfigError, match="colour"):
        state.update_script(colour="red")
    assert state.script.step == 2


async def test_shared_state_wakes_waiters_on_change() -> None:
    state = SharedState()
    seen = state.version
    waiter = asyncio.ensure_future(state.wait_changed(seen))
    await asyncio.sleep(0)
    assert not waiter.done()
    state.set_telemetry(Telemetry(t=1.0, imu_angles=(0, 0, 5), joint_angles=(0, 0, 5)))
    assert await waiter == seen + 1
    assert state.telemetry is not None
    assert state.telemetry.t == 1.0
    unchanged = state.version
    state.update_script(mode="manual")  # no actual change: no wake-up
    assert state.version == unchanged


async def test_shared_state_fans_events_out_to_subscribers() -> None:
    state = SharedState(event_history=2)
    a, b = state.subscribe(), state.subscribe()
    for i in range(3):
        state.emit(OperatorEvent(t=float(i), severity="warning", text=f"event {i}"))
    b.close()
    state.emit(OperatorEvent(t=3.0, text="after b left"))
    state.close()
    assert [e.text for e in state.events] == ["event 2", "after b left"]
    assert [e.text async for e in a] == ["event 0", "event 1", "event 2", "after b left"]
    assert [e.text async for e in b] == ["event 0", "event 1", "event 2"]
    assert OperatorEvent(t=0, severity="error", text="x").at_least("warning")
    assert not OperatorEvent(t=0, text="x").at_least("warning")
