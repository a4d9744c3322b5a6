"""The enrolment button: Enter at the terminal, a button or stick on the gimbal's RC inputs, or a fake.

SimpleBGC boards report their six RC input channels (-500..500, -10000 when the signal is lost) in
REALTIME_DATA_3/_4 at offset 20; `RcButton` turns one channel's rising edge past a threshold into a press.
"""

from __future__ import annotations

import asyncio
import struct
from collections.abc import Callable, Sequence
from typing import Protocol

from lookout.errors import GimbalProtocolError
from lookout.runtime.clock import Clock

RC_OFFSET = 20
RC_CHANNELS = 6
RC_LOST = -10000


class Button(Protocol):
    """Something the operator presses to say "now" (enroll the actor in view, ready for the next trigger)."""

    async def pressed(self) -> None:
        """Return at the next press."""
        ...


def parse_rc_channels(payload: bytes) -> tuple[int, ...]:
    """The six RC input channels of a REALTIME_DATA_3 or _4 reply."""
    if len(payload) < RC_OFFSET + 2 * RC_CHANNELS:
        raise GimbalProtocolError(f"REALTIME_DATA: {len(payload)} bytes, too short for the RC channels")
    return struct.unpack_from(f"<{RC_CHANNELS}h", payload, RC_OFFSET)


class RcButton:
    """A press when RC channel `channel` rises past `threshold` (a lost signal never presses)."""

    def __init__(
        self,
        read: Callable[[], Sequence[int] | None],
        clock: Clock,
        channel: int = 0,
        threshold: int = 250,
        poll_s: float = 0.02,
    ) -> None:
        if not 0 <= channel < RC_CHANNELS:
            raise ValueError(f"RC channel {channel}: the board reports channels 0..{RC_CHANNELS - 1}")
        self._read, self._clock = read, clock
        self.channel, self.threshold, self._poll_s = channel, threshold, poll_s

    async def pressed(self) -> None:
        """Wait for the channel to be released (or lost), then pushed past the threshold."""
        armed = False
        while True:
            values = self._read()
            value = values[self.channel] if values is not None else RC_LOST
            if value == RC_LOST or value < self.threshold:
                armed = True
            elif armed:
                return
            await self._clock.sleep(self._poll_s)


class FakeButton:
    """Pressed by the test with `press()`."""

    def __init__(self) -> None:
        self._presses: asyncio.Queue[None] = asyncio.Queue()

    def press(self) -> None:
        """One press."""
        self._presses.put_nowait(None)

    async def pressed(self) -> None:
        """Return at the next press."""
        await self._presses.get()


class ButtonOperator:
    """Startup prompts answered by any of `buttons` (each press is Enter); "s" (skip) is never answered."""

    def __init__(self, buttons: Sequence[Button]) -> None:
        if not buttons:
            raise ValueError("ButtonOperator needs at least one button")
        self._buttons = tuple(buttons)

    async def ask(self, prompt: str) -> str:
        """Wait for the first press of any button; returns "" (Enter)."""
        waits = [asyncio.ensure_future(b.pressed()) for b in self._buttons]
        try:
            await asyncio.wait(waits, return_when=asyncio.FIRST_COMPLETED)
        finally:
            for wait in waits:
                wait.cancel()
        return ""
