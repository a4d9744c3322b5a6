"""The daemon's speech input: the listening task, the recogniser following the step, the trigger check.

Each phrase heard is said and acted on, except while the trigger check's rehearsal channel is open: then
it only goes to that channel. A microphone that fails turns speech commands off for the rest of the take.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from lookout.audio.choose import active_phrases, build_recogniser
from lookout.audio.microphone import Microphone
from lookout.audio.recogniser import Heard, Recogniser, listen
from lookout.errors import AudioError
from lookout.runtime.events import Severity
from lookout.runtime.queues import FifoChannel
from lookout.script.model import ScriptFile
from lookout.script.runner import RunnerOutput
from lookout.settings import Settings


class SpeechInput:
    """One LookOut's microphone and recogniser: each phrase heard goes to `hear`, or to the rehearsal."""

    def __init__(
        self,
        settings: Settings,
        microphone: Microphone | None,
        recogniser: Recogniser | None,
        phrases: Callable[[], tuple[str, ...]],
        say: Callable[[Severity, str, str], None],
        hear: Callable[[str], object],
    ) -> None:
        self.settings, self.microphone, self.recogniser = settings, microphone, recogniser
        self._phrases, self._say, self._hear = phrases, say, hear
        self._step: tuple[ScriptFile, RunnerOutput] | None = None
        self._told: tuple[ScriptFile, Recogniser, str, int] | None = None
        self._rehearsal: FifoChannel[Heard] | None = None

    def rehearse(self) -> FifoChannel[Heard]:
        """A new rehearsal channel: until it is closed, every phrase heard goes there instead of acting."""
        self._rehearsal = FifoChannel()
        return self._rehearsal

    def follow_step(self, script: ScriptFile, out: RunnerOutput) -> None:
        """Listen for what can happen now, telling the recogniser only when its script or step changed;
        a reloaded script's new phrases are not in the recogniser."""
        self._step = script, out
        recogniser = self.recogniser
        if recogniser is None or self._told_already(script, recogniser, out):
            return
        self._told = script, recogniser, out.script_id, out.step_index
        active = active_phrases(script, out.script_id, out.step_index)
        recogniser.set_active([p for p in active if p in recogniser.phrases])

    async def listen(self) -> None:
        """The speech task: build the recogniser if none was given, then act on every phrase heard."""
        assert self.microphone is not None
        if self.recogniser is None:
            recogniser = await asyncio.to_thread(build_recogniser, self.settings, self._phrases())
            self.recogniser = recogniser.recogniser
            if recogniser.note:
                self._say("warning", recogniser.note, "speech")
        if self._step is not None:
            self.follow_step(*self._step)
        try:
            async for heard in listen(self.microphone, self.recogniser, self._rehearsing):
                if self._rehearsing():
                    assert self._rehearsal is not None
                    self._rehearsal.put_nowait(heard)  # only checked, not acted on
                    continue
                self._say("info", f"heard {heard.phrase}", "speech")
                self._hear(heard.phrase)
        except AudioError as exc:  # no microphone: said once, and the take goes on without speech
            self.microphone = None
            self._say("warning", f"{exc}; speech commands are off (type them instead)", "speech")

    def _told_already(self, script: ScriptFile, recogniser: Recogniser, out: RunnerOutput) -> bool:
        """True when `recogniser` was last told the active phrases of this very script file and step."""
        if self._told is None:
            return False
        told_script, told_recogniser, script_id, step = self._told
        same = told_script is script and told_recogniser is recogniser
        return same and (script_id, step) == (out.script_id, out.step_index)

    def _rehearsing(self) -> bool:
        return self._rehearsal is not None and not self._rehearsal.closed
