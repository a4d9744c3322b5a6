"""Optional Porcupine wake-word recogniser: only with the user's Picovoice AccessKey and keyword files."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lookout.audio.microphone import SAMPLE_RATE, AudioBlock
from lookout.audio.recogniser import Heard, normalise_phrase
from lookout.errors import AudioError


class PorcupineRecogniser:
    """Porcupine keyword spotting; keyword file i reports phrase i (default: its name before '_')."""

    def __init__(
        self,
        access_key: str,
        keyword_paths: Sequence[Path],
        phrases: Sequence[str] | None = None,
        sensitivity: float = 0.5,
    ) -> None:
        if not access_key:
            raise AudioError("Porcupine needs a Picovoice AccessKey")
        if not keyword_paths:
            raise AudioError("Porcupine needs at least one keyword file (.ppn)")
        missing = [str(p) for p in keyword_paths if not Path(p).is_file()]
        if missing:
            raise AudioError(f"Porcupine keyword file(s) not found: {', '.join(missing)}")
        names = phrases or [Path(p).stem.split("_")[0].replace("-", " ") for p in keyword_paths]
        if len(names) != len(keyword_paths):
            raise AudioError(f"{len(keyword_paths)} keyword files but {len(names)} phrases")
        self.phrases = tuple(normalise_phrase(n) for n in names)
        try:
            import pvporcupine
        except ImportError as exc:
            raise AudioError(f"Porcupine unavailable: {exc}") from exc
        try:
            self._engine: Any = pvporcupine.create(
                access_key=access_key,
                keyword_paths=[str(p) for p in keyword_paths],
                sensitivities=[sensitivity] * len(keyword_paths),
            )
        except Exception as exc:  # pvporcupine.PorcupineError and its many subclasses
            lines = [re.sub(r"^\[\d+\]\s+\S+\s+\S+:\s*", "", ln.strip()) for ln in str(exc).splitlines()]
            reason = next((ln for ln in reversed(lines) if " " in ln), type(exc).__name__).rstrip(".")
            raise AudioError(f"Porcupine refused to start: {reason}") from exc
        if self._engine.sample_rate != SAMPLE_RATE:
            raise AudioError(f"Porcupine wants {self._engine.sample_rate} Hz audio")
        self._frame = int(self._engine.frame_length)
        self._pending = np.zeros(0, dtype=np.int16)
        self._active = set(self.phrases)
        self.accept_all = False

    def set_active(self, phrases: Iterable[str] | None) -> None:
        """Report only `phrases` from now on (None: all); Porcupine keeps listening for every keyword."""
        self._active = set(self.phrases) if phrases is None else {normalise_phrase(p) for p in phrases}

    def feed(self, block: AudioBlock) -> list[Heard]:
        """Take the next block; returns the keywords detected in it."""
        data = np.concatenate([self._pending, block.samples])
        start_t = block.t_end - len(data) / SAMPLE_RATE
        heard: list[Heard] = []
        n = len(data) - len(data) % self._frame
        for start in range(0, n, self._frame):
            index = self._engine.process(data[start : start + self._frame].tolist())
            if index >= 0 and self.phrases[index] in self._active:
                end_t = start_t + (start + self._frame) / SAMPLE_RATE
                heard.append(Heard(t=end_t, phrase=self.phrases[index], text=self.phrases[index]))
        self._pending = data[n:]
        return heard

    def finish(self) -> list[Heard]:
        """End of the stream: keyword spotting keeps no open utterance."""
        self._pending = np.zeros(0, dtype=np.int16)
        return []

    def close(self) -> None:
        """Release the Porcupine engine."""
        self._engine.delete()
