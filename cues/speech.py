"""Speech: fires when the recogniser hears the cue's phrase while its step is current."""

from __future__ import annotations

from typing import ClassVar, Literal

from cues.base import Cue, CueInput, CueWatcher
from lookout.script.fields import Phrase


class SpeechCue(Cue):
    """Fires when `phrase` is heard (compared after normalisation)."""

    type: Literal["speech"] = "speech"
    phrase: Phrase
    phrase_fields: ClassVar[tuple[str, ...]] = ("phrase",)

    def watch(self, start_t: float) -> CueWatcher:
        """A watcher for this phrase."""
        return _PhraseWatcher(self.phrase)

    def describe(self) -> str:
        """'heard <phrase>'."""
        return f"heard {self.phrase}"


class _PhraseWatcher(CueWatcher):
    def __init__(self, phrase: str) -> None:
        self._phrase = phrase

    def update(self, inp: CueInput) -> bool:
        return inp.phrase == self._phrase


CUE = SpeechCue
