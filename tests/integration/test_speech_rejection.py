"""Near-misses through the real recogniser while a step runs: espeak-ng speech rendered at test time and fed
through the LookOut API (fake camera, detector and gimbal; fake clock) must neither move nor stop the camera.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable

import numpy as np
import pytest

from lookout.audio.microphone import BLOCK_SAMPLES, SAMPLE_RATE, AudioBlock, Samples
from lookout.audio.recogniser import DEFAULT_PHONE_THRESHOLD, Heard, PocketSphinxRecogniser
from lookout.audio.synth import synthesise_stream
from lookout.runtime.lookout_state import script_phrases
from lookout.script.loader import parse_script
from tests.integration.test_audio_speech import WARM_UP, speech_tools  # noqa: F401
from tests.unit.test_daemon_loop import PERSON, SCRIPT, _enroll, _lookout, run_for

NEAR_MISSES = ["lookout shop", "lookout neck", "cut the glue", "look at me", "the next one is blue"]
"""A sound or a word away from `lookout stop`, `lookout next` and the step's cue `cut to blue`."""


class GatedMicrophone:
    """The samples as blocks once `open` is set; calls `at_mark` when the stream passes `mark_s`."""

    def __init__(self, samples: Samples, mark_s: float, at_mark: Callable[[], None]) -> None:
        self.samples, self.mark_s, self.at_mark = samples, mark_s, at_mark
        self.open = asyncio.Event()
        self.done = False

    async def blocks(self) -> AsyncIterator[AudioBlock]:
        await self.open.wait()
        marked = False
        for start in range(0, len(self.samples), BLOCK_SAMPLES):
            t = start / SAMPLE_RATE
            if not marked and t >= self.mark_s:
                marked = True
                self.at_mark()
            yield AudioBlock(t, self.samples[start : start + BLOCK_SAMPLES])
            await asyncio.sleep(0)
        self.done = True


async def _talk_during_a_step(near_misses: list[str]) -> tuple[list[tuple[str, int]], list[str], list[Heard]]:
    """Say `near_misses` while an automatic step follows the actor; returns (mode, step) after the talk,
    what LookOut said it heard, and the grammar hypotheses its check turned down."""
    from lookout.runtime.clock import FakeClock

    samples, ends = synthesise_stream([WARM_UP, *near_misses, "the weather is nice"], "en-gb-x-rp", 160)
    noise = np.random.default_rng(0).normal(0, 30, len(samples))
    samples = np.clip(samples + noise, -32768, 32767).astype(np.int16)
    script = parse_script(SCRIPT)
    snapshots: list[tuple[str, int]] = []
    clock = FakeClock()
    lo_box: list[object] = []

    def at_mark() -> None:
        state = lo_box[0].state  # type: ignore[attr-defined]
        snapshots.append((state.mode, state.step))

    mic = GatedMicrophone(samples, ends[-2] + 1.0, at_mark)
    recogniser = PocketSphinxRecogniser(script_phrases(script))
    lo, gimbal, speaker, _ = _lookout(clock, frames=20000, microphone=mic, recogniser=recogniser)
    lo_box.append(lo)
    async with lo:
        await run_for(clock, 0.2)
        await _enroll(lo, clock, PERSON)
        lo.command("automatic")
        await run_for(clock, 0.5)
        assert any(c.yaw_dps != 0 for _, c in gimbal.commands[-10:]), "following the actor before the talk"
        mic.open.set()
        for _ in range(3000):
            if mic.done:
                break
            await run_for(clock, 0.02)
        assert any(c.yaw_dps != 0 for _, c in gimbal.commands[-10:]), "still following the actor"
    heard = [s for s in speaker.said if s.startswith("heard ")]
    rejected = [c for c in recogniser.candidates if not recogniser.thresholds.accepts(c)]
    return snapshots, heard, rejected


@pytest.mark.usefixtures("speech_tools")
async def test_near_misses_during_a_step_neither_move_nor_stop_the_camera() -> None:
    snapshots, heard, rejected = await _talk_during_a_step([n for n in NEAR_MISSES if n != "lookout neck"])
    assert snapshots == [("automatic", 0)], f"near-misses acted: {heard}"
    assert heard == []
    assert rejected, (
        "the grammar took some near-misses for commands and the confidence check turned them down"
    )


@pytest.mark.usefixtures("speech_tools")
async def test_every_near_miss_including_lookout_neck_leaves_the_step_alone() -> None:
    snapshots, heard, rejected = await _talk_during_a_step(NEAR_MISSES)
    assert snapshots == [("automatic", 0)], f"near-misses acted: {heard}"
    assert heard == []
    # In this stream "lookout neck" beats every decoy as "lookout next" (measured 0.42); the phone check
    # turns it down because the S of "next" was never said.
    unsaid = [c for c in rejected if c.phrase == "lookout next"]
    assert unsaid, f"'lookout neck' was not taken for 'lookout next' at all: {rejected}"
    assert all(c.weakest_phone < DEFAULT_PHONE_THRESHOLD for c in unsaid), unsaid
