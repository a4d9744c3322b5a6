"""The enrolment button: RC channel edges, the fake button, and startup answered by a press."""

from __future__ import annotations

import asyncio
import struct

import pytest

from lookout.errors import GimbalProtocolError
from lookout.gimbal.realtime import RT4_SIZE
from lookout.runtime.buttons import RC_LOST, ButtonOperator, FakeButton, RcButton, parse_rc_channels
from lookout.runtime.clock import FakeClock


def test_rc_channels_are_read_from_offset_20_of_realtime_data() -> None:
    payload = bytearray(RT4_SIZE)
    struct.pack_into("<6h", payload, 20, 1, -2, 300, 4, RC_LOST, 500)
    assert parse_rc_channels(bytes(payload)) == (1, -2, 300, 4, RC_LOST, 500)
    with pytest.raises(GimbalProtocolError, match="too short"):
        parse_rc_channels(bytes(25))


async def test_an_rc_button_presses_on_a_rising_edge_only() -> None:
    clock = FakeClock()
    channel_0: list[int | None] = [400, 400, 0, None, RC_LOST, 100, 300]  # None: no telemetry yet
    reads: list[int] = []

    def read() -> tuple[int, ...] | None:
        value = channel_0[min(len(reads), len(channel_0) - 1)]
        reads.append(1)
        return None if value is None else (value, 0, 0, 0, 0, 0)

    button = RcButton(read, clock, channel=0)
    press = asyncio.ensure_future(button.pressed())
    for _ in range(20):
        if press.done():
            break
        await clock.advance(0.02)
        await asyncio.sleep(0)
    assert press.done(), "the push after the release is a press"
    assert len(reads) == len(channel_0), "held at start, then released and lost: no press until pushed"


def test_an_rc_button_refuses_a_channel_the_board_does_not_have() -> None:
    with pytest.raises(ValueError, match=r"channels 0\.\.5"):
        RcButton(lambda: None, FakeClock(), channel=6)


async def test_startup_prompts_are_answered_by_any_button() -> None:
    terminal, gimbal = FakeButton(), FakeButton()
    operator = ButtonOperator([terminal, gimbal])
    answer = asyncio.ensure_future(operator.ask("point the camera at red and press Enter"))
    await asyncio.sleep(0)
    assert not answer.done()
    gimbal.press()
    assert await asyncio.wait_for(answer, 1.0) == ""
