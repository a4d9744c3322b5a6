"""The shared state of a running LookOut: validated script state, latest observations, telemetry, events."""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import AsyncIterator, Callable
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from lookout.errors import ConfigError
from lookout.gimbal.interface import Telemetry
from lookout.observations import FrameObservation
from lookout.runtime.events import OperatorEvent
from lookout.runtime.queues import LatestChannel

Mode = Literal["manual", "automatic", "safe_stop"]
"""manual: the operator steers; automatic: the script drives the gimbal; safe_stop: halted after a failure."""


class ScriptState(BaseModel):
    """Where the script stands: the mode, the running script and its step."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    mode: Mode = "manual"
    script_id: str | None = None
    step: int = Field(0, ge=0)
    step_started_t: float | None = Field(None, description="clock time the current step began")


class SharedState:
    """The one mutable state object the tasks share; every change bumps `version` and wakes waiters."""

    def __init__(self, event_history: int = 200, subscriber_queue: int = 1000) -> None:
        self._script = ScriptState()
        self._observation: FrameObservation | None = None
        self._telemetry: Telemetry | None = None
        self._events: deque[OperatorEvent] = deque(maxlen=event_history)
        self._subscribers: list[LatestChannel[OperatorEvent]] = []
        self._subscriber_queue = subscriber_queue
        self._listeners: list[Callable[[OperatorEvent], None]] = []
        self._version = 0
        self._changed = asyncio.Event()

    @property
    def version(self) -> int:
        """Counts changes; pass it to `wait_changed` to wait for the next one."""
        return self._version

    @property
    def script(self) -> ScriptState:
        """The current validated script state."""
        return self._script

    @property
    def observation(self) -> FrameObservation | None:
        """The latest tracker output, or None before the first frame."""
        return self._observation

    @property
    def telemetry(self) -> Telemetry | None:
        """The latest gimbal telemetry, or None before the first sample."""
        return self._telemetry

    @property
    def events(self) -> list[OperatorEvent]:
        """The most recent operator events, oldest first."""
        return list(self._events)

    def update_script(self, **changes: Any) -> ScriptState:
        """Validate and apply changes to the script state; raises ConfigError naming a bad field."""
        try:
            new = ScriptState.model_validate({**self._script.model_dump(), **changes})
        except ValidationError as exc:
            details = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors())
            raise ConfigError(f"invalid script state change {changes}: {details}") from exc
        if new != self._script:
            self._script = new
            self._bump()
        return new

    def set_observation(self, observation: FrameObservation) -> None:
        """Store the latest tracker output."""
        self._observation = observation
        self._bump()

    def set_telemetry(self, telemetry: Telemetry) -> None:
        """Store the latest gimbal telemetry."""
        self._telemetry = telemetry
        self._bump()

    @property
    def subscribers(self) -> int:
        """How many subscriptions are open."""
        return sum(not s.closed for s in self._subscribers)

    def emit(self, event: OperatorEvent) -> None:
        """Record an operator event and hand it to every open subscription (a full one drops its oldest)."""
        self._events.append(event)
        for listener in self._listeners:
            listener(event)
        self._subscribers = [s for s in self._subscribers if not s.closed]
        for channel in self._subscribers:
            channel.put(event)
        self._bump()

    def add_listener(self, listener: Callable[[OperatorEvent], None]) -> None:
        """Call `listener` synchronously with every event emitted from now on (the take log)."""
        self._listeners.append(listener)

    def subscribe(self) -> LatestChannel[OperatorEvent]:
        """A channel receiving every event emitted from now on, holding at most `subscriber_queue` of them
        unread (older ones are dropped and counted); close it or `unsubscribe` to leave."""
        channel: LatestChannel[OperatorEvent] = LatestChannel(self._subscriber_queue)
        self._subscribers.append(channel)
        return channel

    def read_events(self) -> AsyncIterator[OperatorEvent]:
        """Every event emitted from now on, as `subscribe` holds them; a reader that stops (aclose,
        cancel, dropped) unsubscribes."""
        return _read_events(self, self.subscribe())

    def unsubscribe(self, channel: LatestChannel[OperatorEvent]) -> None:
        """Close `channel` and stop handing it events."""
        channel.close()
        if channel in self._subscribers:
            self._subscribers.remove(channel)

    def close(self) -> None:
        """Close every subscription so their readers finish."""
        for channel in self._subscribers:
            channel.close()
        self._subscribers.clear()

    async def wait_changed(self, since: int) -> int:
        """Wait until `version` differs from `since`; returns the new version."""
        while self._version == since:
            await self._changed.wait()
        return self._version

    def _bump(self) -> None:
        self._version += 1
        changed, self._changed = self._changed, asyncio.Event()
        changed.set()


async def _read_events(
    shared: SharedState, channel: LatestChannel[OperatorEvent]
) -> AsyncIterator[OperatorEvent]:
    try:
        async for event in channel:
            yield event
    finally:
        shared.unsubscribe(channel)
