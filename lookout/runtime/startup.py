"""Guided startup: enroll each actor, say each trigger once, then manual mode until automatic is asked for."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

from lookout.audio.recogniser import Heard
from lookout.errors import ConfigError, LookOutError
from lookout.observations import Box
from lookout.runtime.daemon import LookOut
from lookout.runtime.queues import FifoChannel

WEAK_MARGIN = 0.5
"""A rehearsed phrase scoring less than this above the default threshold is weak: said, and asked again."""
CALIBRATION_MARGIN = 0.5
"""A phrase's threshold is its rehearsal score less this (never above the default)."""
THRESHOLD_FLOOR = -1.5
"""No calibrated threshold goes below this: a phrase heard only that weakly is not trusted."""


class Operator(Protocol):
    """Whoever answers the startup prompts: a terminal, a test, a web monitor."""

    async def ask(self, prompt: str) -> str:
        """Show `prompt` and return the operator's answer (a line of text; "" for Enter)."""
        ...


@dataclass(frozen=True, slots=True)
class StartupPlan:
    """What guided startup does: boxes given up front, whether to rehearse the triggers, automatic at end."""

    boxes: Mapping[str, Box] = field(default_factory=dict)
    rehearse: bool = False
    rehearse_timeout_s: float = 10.0
    automatic: bool = False


def parse_enroll(values: list[str]) -> dict[str, Box]:
    """`actor=x,y,w,h` flags as boxes; ConfigError naming the bad flag."""
    boxes: dict[str, Box] = {}
    for value in values:
        actor, sep, numbers = value.partition("=")
        parts = numbers.split(",")
        try:
            if not sep or not actor or len(parts) != 4:
                raise ValueError("expected actor=x,y,w,h")
            x, y, w, h = (float(p) for p in parts)
        except ValueError as exc:
            raise ConfigError(f"--enroll {value!r}: {exc} (e.g. --enroll walker=310,120,60,170)") from exc
        if w <= 0 or h <= 0:
            raise ConfigError(f"--enroll {value!r}: width and height must be positive")
        boxes[actor.strip()] = (x, y, w, h)
    return boxes


async def guided_startup(
    lo: LookOut, plan: StartupPlan, operator: Operator | None, tell: Callable[[str], None]
) -> None:
    """Enroll every actor (given box, else Enter for the detection nearest the centre), rehearse, go manual.

    Without an operator, actors with no box are enrolled from the detection nearest the frame centre.
    """
    unknown = sorted(set(plan.boxes) - {a.id for a in lo.script.actors})
    if unknown:
        known = ", ".join(a.id for a in lo.script.actors)
        raise ConfigError(f"--enroll names {', '.join(unknown)}: not actors of {lo.script.name} ({known})")
    tell = _spoken(lo, tell)
    for actor in lo.script.actors:
        await _enroll(lo, actor.id, plan.boxes.get(actor.id), operator, tell)
    if plan.rehearse:
        await rehearse_triggers(lo, operator, tell, plan.rehearse_timeout_s)
    automatic = lo.script.commands.phrase("automatic")
    if plan.automatic:
        lo.command("automatic")
    else:
        tell(f"manual mode: say {automatic!r} (or type go) for automatic")


def _spoken(lo: LookOut, tell: Callable[[str], None]) -> Callable[[str], None]:
    """`tell`, and said aloud through LookOut's speaker (in order with every other message)."""

    def both(text: str) -> None:
        tell(text)
        lo.say("info", text, "setup")

    return both


async def _ask(operator: Operator, prompt: str, tell: Callable[[str], None]) -> str:
    tell(prompt)
    return await operator.ask(prompt)


async def _enroll(
    lo: LookOut, actor: str, box: Box | None, operator: Operator | None, tell: Callable[[str], None]
) -> None:
    while True:
        if box is None and operator is not None:
            await _ask(operator, f"point the camera at {actor} and press Enter to enroll them", tell)
        try:
            used = await lo.enroll(actor, box=box)
        except LookOutError as exc:
            if operator is None or box is not None:
                raise
            tell(f"could not enroll {actor}: {exc}; try again")
            continue
        tell(f"enrolled {actor} at {', '.join(f'{v:.0f}' for v in used)}")
        return


async def rehearse_triggers(
    lo: LookOut, operator: Operator | None, tell: Callable[[str], None], timeout_s: float
) -> dict[str, bool]:
    """Ask for each phrase once, score it and set its threshold from the score; a weak or unheard phrase
    is said and asked again once. Returns phrase -> recognised; scores go to `lo.calibration`."""
    if not lo.listening:
        tell("no microphone: trigger check skipped")
        return {}
    heard = lo.rehearse()
    results: dict[str, bool] = {}
    try:
        for phrase in lo.phrases:
            for attempt in range(2):
                if operator is not None:
                    again = "again" if attempt else "once"
                    answer = await _ask(
                        operator, f"say {phrase!r} {again} (Enter when ready, s to skip)", tell
                    )
                    if answer.strip().lower() == "s":
                        break
                got = await _wait_for(heard, phrase, timeout_s)
                results[phrase] = got is not None
                verdict = calibrate(lo, phrase, got)
                tell(verdict.text)
                if not verdict.retry or operator is None:
                    break
    finally:
        heard.close()
    return results


@dataclass(frozen=True, slots=True)
class Verdict:
    """What the trigger check says about one phrase, and whether to ask for it again."""

    text: str
    retry: bool


def calibrate(lo: LookOut, phrase: str, heard: Heard | None) -> Verdict:
    """Store what was heard for `phrase` and its score, and set the phrase's threshold from it."""
    thresholds = getattr(lo.recogniser, "thresholds", None)
    lo.calibration[phrase] = (heard.text, heard.confidence) if heard is not None else ("", float("-inf"))
    if heard is None:
        return Verdict(f"{phrase!r}: not heard; check the microphone", True)
    if thresholds is None or heard.confidence == float("inf"):  # a keyword engine: nothing to calibrate
        return Verdict(f"{phrase!r}: recognised", False)
    default = thresholds.default
    thresholds.per_phrase[phrase] = max(min(default, heard.confidence - CALIBRATION_MARGIN), THRESHOLD_FLOOR)
    if heard.weakest_phone < thresholds.phone:  # not lowered per phrase: a near-miss lacks just such a sound
        return Verdict(
            f"{phrase!r}: heard, but one of its sounds was unclear (phone score {heard.weakest_phone:.0f}); "
            "say it once more",
            True,
        )
    if heard.confidence < default + WEAK_MARGIN:
        return Verdict(
            f"{phrase!r}: heard, but weakly (score {heard.confidence:.1f}); say it once more", True
        )
    return Verdict(f"{phrase!r}: recognised (score {heard.confidence:.1f})", False)


async def _wait_for(heard: FifoChannel[Heard], phrase: str, timeout_s: float) -> Heard | None:
    """The first hearing of `phrase` within `timeout_s`, else None."""

    async def until() -> Heard:
        while True:
            got = await heard.get()
            if got.phrase == phrase:
                return got

    try:
        return await asyncio.wait_for(until(), timeout_s)
    except (TimeoutError, LookOutError):
        return None
