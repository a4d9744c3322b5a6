"""Which recogniser a running LookOut uses, and which phrases it listens for at each step."""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from lookout.audio.microphone import AudioBlock
from lookout.audio.recogniser import Heard, PocketSphinxRecogniser, Recogniser, normalise_phrase
from lookout.errors import AudioError
from lookout.script.model import COMMAND_NAMES, ScriptFile
from lookout.settings import Settings

log = logging.getLogger(__name__)


def active_phrases(script: ScriptFile, script_id: str | None, step: int) -> tuple[str, ...]:
    """What can happen now: the commands and call phrases always, a cue phrase only on its own step."""
    phrases = [script.commands.phrase(name) for name in COMMAND_NAMES]
    phrases += [s.call_phrase for s in script.scripts if s.call_phrase]
    current = next((s for s in script.scripts if s.id == script_id), script.scripts[0])
    until = current.steps[min(step, len(current.steps) - 1)].until
    if until is not None:
        phrases += list(until.phrases())
    return tuple(dict.fromkeys(normalise_phrase(p) for p in phrases))


@dataclass(frozen=True, slots=True)
class Chosen:
    """The recogniser to use, and a line to say about the choice (a refused Porcupine key), if any."""

    recogniser: Recogniser
    note: str | None = None


class CombinedRecogniser:
    """Porcupine for the phrases it has keywords for, PocketSphinx for the rest; both hear every block."""

    def __init__(self, keywords: Recogniser, rest: Recogniser | None) -> None:
        self._parts = [r for r in (keywords, rest) if r is not None]
        self.phrases = tuple(dict.fromkeys(p for r in self._parts for p in r.phrases))
        self.accept_all = False

    def set_active(self, phrases: Iterable[str] | None) -> None:
        """Pass on to each part the active phrases it knows."""
        wanted = None if phrases is None else set(phrases)
        for part in self._parts:
            part.set_active(None if wanted is None else [p for p in part.phrases if p in wanted])

    def feed(self, block: AudioBlock) -> list[Heard]:
        """Every part's phrases heard in this block, in time order."""
        for part in self._parts:
            part.accept_all = self.accept_all
        return sorted((h for part in self._parts for h in part.feed(block)), key=lambda h: h.t)

    def finish(self) -> list[Heard]:
        """Every part's open utterance."""
        return sorted((h for part in self._parts for h in part.finish()), key=lambda h: h.t)


def build_recogniser(settings: Settings, phrases: Sequence[str]) -> Chosen:
    """Porcupine (with PocketSphinx for phrases without a keyword) when the settings give an AccessKey and
    keyword files; otherwise, or when Porcupine refuses, PocketSphinx alone."""
    audio = settings.audio
    key = audio.porcupine_access_key.get_secret_value() if audio.porcupine_access_key else ""
    if not key and not audio.porcupine_keywords:
        return Chosen(PocketSphinxRecogniser(phrases))
    if not key or not audio.porcupine_keywords:
        missing = (
            "an AccessKey (audio.porcupine_access_key)"
            if not key
            else "keyword files (audio.porcupine_keywords)"
        )
        return Chosen(
            PocketSphinxRecogniser(phrases), f"Porcupine needs {missing}; using PocketSphinx instead"
        )
    from lookout.audio.porcupine import PorcupineRecogniser

    try:
        porcupine = PorcupineRecogniser(key, [Path(p) for p in audio.porcupine_keywords])
    except AudioError as exc:
        return Chosen(PocketSphinxRecogniser(phrases), f"{exc}; using PocketSphinx instead")
    wanted = [normalise_phrase(p) for p in phrases]
    unknown = [p for p in porcupine.phrases if p not in wanted]
    if unknown:
        log.warning("Porcupine keywords %s are not phrases of this script; ignored", ", ".join(unknown))
    rest = [p for p in wanted if p not in porcupine.phrases]
    return Chosen(CombinedRecogniser(porcupine, PocketSphinxRecogniser(rest) if rest else None))
