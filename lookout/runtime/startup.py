"""Guided startup: enroll each actor, say each trigger once, then manual mode until automatic is asked for."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

from lookout.errors import ConfigError, LookOutError
from lookout.observations import Box
from lookout.runtime.daemon import LookOut
from lookout.runtime.queues import FifoChannel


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
    for actor in lo.script.actors:
        await _enroll(lo, actor.id, plan.boxes.get(actor.id), operator, tell)
    if plan.rehearse:
        await rehearse_triggers(lo, operator, tell, plan.rehearse_timeout_s)
    automatic = lo.script.commands.phrase("automatic")
    if plan.automatic:
        lo.command("automatic")
    else:
        tell(f"manual mode: say {automatic!r} (or type go) for automatic")


async def _enroll(
    lo: LookOut, actor: str, box: Box | None, operator: Operator | None, tell: Callable[[str], None]
) -> None:
    while True:
        if box is None and operator is not None:
            await operator.ask(f"point the camera at {actor} and press Enter to enroll them")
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
    """Ask for each phrase once and confirm it was recognised; returns phrase -> recognised."""
    if not lo.listening:
        tell("no microphone: trigger check skipped")
        return {}
    heard = lo.rehearse()
    results: dict[str, bool] = {}
    try:
        for phrase in lo.phrases:
            if operator is not None:
                answer = await operator.ask(f"say {phrase!r} once (Enter when ready, s to skip)")
                if answer.strip().lower() == "s":
                    continue
            results[phrase] = await _wait_for(heard, phrase, timeout_s)
            tell(f"{phrase!r}: " + ("recognised" if results[phrase] else "not heard; check the microphone"))
    finally:
        heard.close()
    return results


async def _wait_for(heard: FifoChannel[str], phrase: str, timeout_s: float) -> bool:
    async def until() -> None:
        while await heard.get() != phrase:
            pass

    try:
        await asyncio.wait_for(until(), timeout_s)
    except (TimeoutError, LookOutError):
        return False
    return True
