"""Guided startup on fakes: --enroll parsing, enrollment prompts, the trigger check, manual until told."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Iterable

import numpy as np
import pytest

from lookout.audio.microphone import AudioBlock
from lookout.audio.recogniser import DEFAULT_PHONE_THRESHOLD, Heard, Thresholds
from lookout.errors import ConfigError
from lookout.runtime.clock import FakeClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.lookout_state import script_phrases
from lookout.runtime.startup import (
    CALIBRATION_MARGIN,
    StartupPlan,
    guided_startup,
    parse_enroll,
    rehearse_triggers,
)
from lookout.script.loader import parse_script
from tests.unit.test_daemon_loop import PERSON, SCRIPT, _lookout, run_for


class QueuedMicrophone:
    """Yields one block each time the test puts a phrase in `said`; the recogniser hears that phrase."""

    def __init__(self) -> None:
        self.said: asyncio.Queue[str] = asyncio.Queue()
        self.phrase = ""

    async def blocks(self) -> AsyncIterator[AudioBlock]:
        while True:
            self.phrase = await self.said.get()
            yield AudioBlock(0.0, np.zeros(480, np.int16))


class EchoRecogniser:
    """Hears exactly what the microphone was told."""

    def __init__(self, mic: QueuedMicrophone, confidence: float = 2.0, weakest_phone: float = -10.0) -> None:
        self.mic = mic
        self.weakest_phone = weakest_phone
        self.phrases: tuple[str, ...] = ()
        self.accept_all = False
        self.active: tuple[str, ...] | None = None
        self.told = 0
        """How many times the active phrases were set."""
        self.thresholds = Thresholds()
        self.confidence = confidence

    def set_active(self, phrases: Iterable[str] | None) -> None:
        self.told += 1
        self.active = None if phrases is None else tuple(phrases)

    def feed(self, block: AudioBlock) -> list[Heard]:
        phrase = self.mic.phrase
        return [Heard(block.t, phrase, phrase, self.confidence, weakest_phone=self.weakest_phone)]

    def finish(self) -> list[Heard]:
        return []


class Operator:
    """Answers every prompt with Enter and records them."""

    def __init__(self) -> None:
        self.prompts: list[str] = []

    async def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        return "s" if "say" in prompt and "lookout" in prompt else ""


def test_parse_enroll_reads_boxes_and_names_bad_flags() -> None:
    assert parse_enroll(["walker=1,2,30,40"]) == {"walker": (1.0, 2.0, 30.0, 40.0)}
    with pytest.raises(ConfigError, match="'walker=1,2,3'"):
        parse_enroll(["walker=1,2,3"])
    with pytest.raises(ConfigError, match="positive"):
        parse_enroll(["walker=1,2,0,4"])
    with pytest.raises(ConfigError, match="actor=x,y,w,h"):
        parse_enroll(["1,2,3,4"])


async def test_startup_enrolls_on_enter_and_stays_manual() -> None:
    clock = FakeClock()
    lo, gimbal, _, _ = _lookout(clock)
    operator = Operator()
    told: list[str] = []
    async with lo:
        task = asyncio.ensure_future(guided_startup(lo, StartupPlan(), operator, told.append))
        while not task.done():
            await run_for(clock, 0.05)
        task.result()
        assert "person" in lo.state.enrolled
        assert lo.state.mode == "manual"
        assert any("press Enter to enroll" in p for p in operator.prompts)
        assert any("enrolled person" in t for t in told)
        assert any("'lookout go'" in t for t in told)
    assert all(c.yaw_dps == 0 for _, c in gimbal.commands)


class SilentOperator:
    """Never answers a prompt (an operator away from the terminal)."""

    def __init__(self) -> None:
        self.prompts: list[str] = []

    async def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        await asyncio.Event().wait()
        return ""


async def test_a_shutdown_request_during_a_prompt_ends_startup_and_leaves_the_gimbal_safe() -> None:
    clock = FakeClock()
    lo, gimbal, _, _ = _lookout(clock)
    operator = SilentOperator()
    async with lo:
        startup = guided_startup(lo, StartupPlan(), operator, print)
        run = asyncio.ensure_future(lo.supervisor.unless_shutdown(startup))
        while not operator.prompts:
            await run_for(clock, 0.05)
        lo.supervisor.request_shutdown("signal SIGINT")  # what the SIGINT handler does
        assert await run is False
        assert lo.state.enrolled == ()
    assert gimbal.closed
    assert gimbal.released
    assert gimbal.last_command.yaw_dps == 0


async def test_unless_shutdown_returns_what_the_work_did() -> None:
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock)

    async def fails() -> None:
        raise ConfigError("bad plan")

    async with lo:
        assert await lo.supervisor.unless_shutdown(asyncio.sleep(0)) is True
        with pytest.raises(ConfigError, match="bad plan"):
            await lo.supervisor.unless_shutdown(fails())


async def test_startup_with_a_box_for_an_unknown_actor_is_refused() -> None:
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock)
    async with lo:
        with pytest.raises(ConfigError, match="nobody"):
            await guided_startup(lo, StartupPlan({"nobody": PERSON}), None, print)


async def test_automatic_plan_goes_automatic_after_enrollment() -> None:
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock)
    async with lo:
        task = asyncio.ensure_future(guided_startup(lo, StartupPlan({"person": PERSON}, automatic=True), None,
                                                    print))  # fmt: skip
        while not task.done():
            await run_for(clock, 0.05)
        task.result()
        assert lo.state.mode == "automatic"


async def test_trigger_check_without_a_microphone_is_skipped() -> None:
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock)
    told: list[str] = []
    async with lo:
        assert await rehearse_triggers(lo, None, told.append, 1.0) == {}
    assert told == ["no microphone: trigger check skipped"]


async def test_trigger_check_confirms_each_phrase_and_acts_on_none() -> None:
    clock = FakeClock()
    mic = QueuedMicrophone()
    lo, _, _, _ = _lookout(clock, microphone=mic, recogniser=EchoRecogniser(mic))
    told: list[str] = []
    async with lo:
        check = asyncio.ensure_future(rehearse_triggers(lo, None, told.append, 0.5))
        await asyncio.sleep(0.01)
        for phrase in lo.phrases:
            if phrase != "cut to blue":  # the last one: never said
                mic.said.put_nowait(phrase)
        results = await check
        assert lo.state.mode == "manual", "phrases said in the trigger check do not act"
        mic.said.put_nowait("lookout go")
        for _ in range(50):
            await asyncio.sleep(0.01)
            if lo.state.mode == "automatic":
                break
        assert lo.state.mode == "automatic", "after the check, phrases act again"
    assert results == {p: p != "cut to blue" for p in lo.phrases}
    assert "'cut to blue': not heard; check the microphone" in told


class RehearsingOperator:
    """Answers Enter to every prompt and says the phrase asked for into the microphone."""

    def __init__(self, mic: QueuedMicrophone, only: set[str]) -> None:
        self.mic, self.only = mic, only
        self.prompts: list[str] = []

    async def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        phrase = prompt.split("'")[1] if prompt.startswith("say '") else ""
        if phrase not in self.only:
            return "s" if phrase else ""
        self.mic.said.put_nowait(phrase)
        return ""


async def test_setup_is_spoken_in_order_from_the_first_message_on() -> None:
    clock = FakeClock()
    mic = QueuedMicrophone()
    lo, _, speaker, _ = _lookout(clock, microphone=mic, recogniser=EchoRecogniser(mic, confidence=2.0))
    operator = RehearsingOperator(mic, {"lookout go"})
    async with lo:
        task = asyncio.ensure_future(guided_startup(lo, StartupPlan(rehearse=True), operator, lambda _: None))
        while not task.done():
            await run_for(clock, 0.05)
        task.result()
        await run_for(clock, 0.1)
    said = speaker.said
    expected = [
        "Manual mode.",
        "LookOut ready",
        "point the camera at person",
        "enrolled person",
        "say 'lookout go' once",
        "'lookout go': recognised (score 2.0)",
        "manual mode: say 'lookout go'",
    ]
    positions = [next((i for i, s in enumerate(said) if s.startswith(e)), -1) for e in expected]
    assert -1 not in positions, f"not all said: {said}"
    assert positions == sorted(positions), said


async def _rehearse_lookout_next(
    mic: QueuedMicrophone, recogniser: EchoRecogniser
) -> tuple[LookOut, RehearsingOperator, list[str], dict[str, bool]]:
    """The trigger check run to its end, the operator saying only 'lookout next'."""
    clock = FakeClock()
    lo, _, _, _ = _lookout(clock, microphone=mic, recogniser=recogniser)
    operator = RehearsingOperator(mic, {"lookout next"})
    told: list[str] = []
    async with lo:
        check = asyncio.ensure_future(rehearse_triggers(lo, operator, told.append, 0.5))
        while not check.done():
            await run_for(clock, 0.05)
    return lo, operator, told, check.result()


async def test_a_weak_trigger_is_said_asked_again_and_its_threshold_lowered() -> None:
    mic = QueuedMicrophone()
    recogniser = EchoRecogniser(mic, confidence=0.1)
    lo, operator, told, results = await _rehearse_lookout_next(mic, recogniser)
    assert results["lookout next"] is True
    asked = [p for p in operator.prompts if "'lookout next'" in p]
    assert [p.split("'")[2].split()[0] for p in asked] == ["once", "again"]
    assert sum("'lookout next': heard, but weakly (score 0.1)" in t for t in told) == 2
    assert recogniser.thresholds.per_phrase["lookout next"] == pytest.approx(0.1 - CALIBRATION_MARGIN)
    assert lo.calibration["lookout next"] == ("lookout next", 0.1)


async def test_a_trigger_with_an_unclear_sound_is_said_and_asked_again() -> None:
    mic = QueuedMicrophone()
    recogniser = EchoRecogniser(mic, confidence=2.0, weakest_phone=-100.0)
    _, operator, told, _ = await _rehearse_lookout_next(mic, recogniser)
    asked = [p for p in operator.prompts if "'lookout next'" in p]
    assert [p.split("'")[2].split()[0] for p in asked] == ["once", "again"]
    assert (
        sum("'lookout next': heard, but one of its sounds was unclear (phone score -100)" in t for t in told)
        == 2
    )
    assert recogniser.thresholds.phone == DEFAULT_PHONE_THRESHOLD  # never lowered for one phrase


def _lookout_hearing_the_script(clock: FakeClock) -> tuple[LookOut, EchoRecogniser]:
    """A LookOut on SCRIPT whose recogniser knows every phrase of the script."""
    mic = QueuedMicrophone()
    recogniser = EchoRecogniser(mic)
    recogniser.phrases = script_phrases(parse_script(SCRIPT))
    lo, _, _, _ = _lookout(clock, microphone=mic, recogniser=recogniser)
    return lo, recogniser


async def test_the_recogniser_listens_for_a_cue_only_on_its_step() -> None:
    clock = FakeClock()
    lo, recogniser = _lookout_hearing_the_script(clock)
    async with lo:
        assert recogniser.active is not None
        assert "cut to blue" in recogniser.active
        lo.command("next")
        assert recogniser.active is not None
        assert "cut to blue" not in recogniser.active
        assert {"lookout go", "lookout stop", "lookout next", "lookout again"} <= set(recogniser.active)


async def test_the_recogniser_is_told_once_per_step_not_once_per_frame() -> None:
    clock = FakeClock()
    lo, recogniser = _lookout_hearing_the_script(clock)
    async with lo:
        await run_for(clock, 0.5)
        frames = lo.results_seen
        assert frames >= 5
        assert recogniser.told == 1
        lo.command("next")
        await run_for(clock, 0.5)
        assert lo.results_seen > frames
        assert recogniser.told == 2
        lo.reload_script(parse_script(SCRIPT))  # a new file at its first step: told again
        await run_for(clock, 0.5)
        assert recogniser.told == 3
        assert recogniser.active is not None
        assert "cut to blue" in recogniser.active


async def test_no_microphone_is_one_spoken_line_and_the_take_goes_on() -> None:
    from lookout.audio.microphone import FakeMicrophone
    from lookout.errors import AudioError

    clock = FakeClock()
    broken = FakeMicrophone(np.zeros(0, np.int16), error=AudioError("cannot open the default input device"))
    lo, _, speaker, _ = _lookout(clock, microphone=broken, recogniser=EchoRecogniser(QueuedMicrophone()))
    async with lo:
        await run_for(clock, 0.3)
        assert not lo.listening
        lo.command("automatic")
        await run_for(clock, 0.1)
        assert lo.state.mode == "automatic"
        assert lo.supervisor.safe_stop_reason is None
    lines = [s for s in speaker.said if "input device" in s]
    assert lines == ["cannot open the default input device; speech commands are off (type them instead)"]
