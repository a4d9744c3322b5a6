"""Speech command recognition: the Recogniser interface, PocketSphinx with a command grammar, and `listen`."""

from __future__ import annotations

import asyncio
import logging
import math
import os
import re
from collections import deque
from collections.abc import AsyncIterator, Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from lookout.audio.microphone import SAMPLE_RATE, AudioBlock, Microphone
from lookout.errors import AudioError

log = logging.getLogger(__name__)

DEFAULT_FILLERS: tuple[str, ...] = (
    "the", "a", "and", "to", "it", "is", "me", "at", "of", "you", "that", "in", "for", "look",
)  # fmt: skip
"""Short common words that speech which is not a command can be decoded as, instead of a command."""


DECODER_OPTIONS: dict[str, Any] = {"beam": 1e-20, "wbeam": 1e-15, "pbeam": 1e-20}
"""PocketSphinx settings unlike its defaults: narrower beams decode ~10x faster (docs/benchmarks.md)."""

DEFAULT_THRESHOLD = 0.1
"""Confidence a phrase needs when none was calibrated for it (chosen on the tuning part of the set together
with the phone threshold, a false command weighing more than a missed one; docs/benchmarks.md)."""
DEFAULT_PHONE_THRESHOLD = -60.0
"""The per-frame acoustic score (against each frame's best senone) every phone of a phrase needs: a sound
the speaker did not say leaves its phone squeezed onto other sounds or noise, far below this."""

ENDPOINT_WINDOW_S = 0.12
"""The endpointer ends an utterance after 90 % of this much non-speech, judged in 10 ms frames by its most
aggressive voice detector (chosen on the tuning streams: 0.2 s after a phrase ends, against 0.46 s with
PocketSphinx's defaults of 0.3 s, 30 ms, loose; no more phrases split; docs/benchmarks.md)."""
VAD_MODE = 3
VAD_FRAME_S = 0.01
PRE_ROLL_S = 0.2
"""Audio before the endpointer's start decision that an utterance is decoded with (quiet onsets, noise
estimate); the decision comes one window after the detected start, so about 0.08 s of this precedes it.
Keeping 0.2 s before the start itself was measured and lost held-out commands (docs/benchmarks.md)."""
CANDIDATES_KEPT = 1000
"""Scored utterances kept for inspection; a long take hears many, only the latest are kept."""


@dataclass(frozen=True, slots=True)
class Heard:
    """A command phrase that ended an utterance at clock time `t` (s); `text` is the whole utterance.

    `confidence` is the phrase's log-likelihood ratio against its best competitor (inf: not scored);
    `weakest_phone` the lowest per-frame acoustic score of its phones, `phones` their alignment.
    """

    t: float
    phrase: str
    text: str
    confidence: float = math.inf
    weakest_phone: float = math.inf
    phones: tuple[tuple[str, int, int], ...] = ()


class Scoring(Protocol):
    """A phrase with its scores (a Heard, or a benchmark's saved decision)."""

    @property
    def phrase(self) -> str: ...
    @property
    def confidence(self) -> float: ...
    @property
    def weakest_phone(self) -> float: ...


@dataclass(slots=True)
class Thresholds:
    """The confidence each phrase needs: calibrated per phrase at rehearsal, else the default."""

    default: float = DEFAULT_THRESHOLD
    per_phrase: dict[str, float] = field(default_factory=dict)
    phone: float = DEFAULT_PHONE_THRESHOLD
    """The per-frame acoustic score every phone of a phrase needs (`Heard.weakest_phone`)."""

    def of(self, phrase: str) -> float:
        """The threshold of `phrase`."""
        return self.per_phrase.get(phrase, self.default)

    def accepts(self, heard: Scoring) -> bool:
        """True when `heard` passes both its phrase's confidence threshold and the phone threshold."""
        return heard.confidence >= self.of(heard.phrase) and heard.weakest_phone >= self.phone


class Recogniser(Protocol):
    """Turns a stream of audio blocks into heard command phrases."""

    phrases: tuple[str, ...]
    accept_all: bool
    """When True (the trigger check), every phrase heard is returned whatever its confidence."""

    def set_active(self, phrases: Iterable[str] | None) -> None:
        """Listen only for `phrases` (a subset of `phrases`) from the next utterance on; None: all."""
        ...

    def feed(self, block: AudioBlock) -> list[Heard]:
        """Take the next block; returns the commands of the utterances that ended in it."""
        ...

    def finish(self) -> list[Heard]:
        """End of the stream: returns the command of an utterance still open."""
        ...


def normalise_phrase(phrase: str) -> str:
    """Lower case, single spaces, letters, digits and apostrophes only."""
    return " ".join(re.sub(r"[^a-z0-9' ]+", " ", phrase.lower()).split())


def build_grammar(phrases: Sequence[str], fillers: Sequence[str]) -> str:
    """A JSGF grammar: optional filler words then a command, or filler words alone."""
    commands = " | ".join(f"( {p} )" for p in phrases)
    lines = ["#JSGF V1.0;", "grammar lookout;", f"<command> = {commands};"]
    if fillers:
        lines.append(f"<filler> = {' | '.join(fillers)};")
        lines.append("public <utterance> = <filler>* <command> | <filler>+;")
    else:
        lines.append("public <utterance> = <command>;")
    return "\n".join(lines) + "\n"


def match_command(words: Sequence[str], phrases: Sequence[str]) -> str | None:
    """The longest phrase the word sequence ends with, or None."""
    best: str | None = None
    for phrase in phrases:
        tail = phrase.split()
        if list(words[-len(tail) :]) == tail and (best is None or len(tail) > len(best.split())):
            best = phrase
    return best


class PocketSphinxRecogniser:
    """PocketSphinx 5 (its bundled US-English model) with a grammar of the command phrases plus fillers."""

    def __init__(
        self,
        phrases: Sequence[str],
        fillers: Sequence[str] = DEFAULT_FILLERS,
        noise_floor: float = 20.0,
        seed: int = 0,
        decoder_options: Mapping[str, Any] | None = None,
        thresholds: Thresholds | None = None,
        verify: bool = True,
        endpoint_window_s: float = ENDPOINT_WINDOW_S,
    ) -> None:
        self.phrases = tuple(dict.fromkeys(normalise_phrase(p) for p in phrases if normalise_phrase(p)))
        if not self.phrases:
            raise AudioError("speech recogniser: no command phrases given")
        try:
            import pocketsphinx
        except ImportError as exc:
            raise AudioError(f"speech recogniser unavailable: {exc}") from exc
        options = {**DECODER_OPTIONS, **(decoder_options or {})}
        self._decoder = pocketsphinx.Decoder(lm=None, logfn=os.devnull, samprate=SAMPLE_RATE, **options)
        self._check_words(self.phrases, "command phrase")
        self.fillers = tuple(f for f in (normalise_phrase(w) for w in fillers) if f)
        self._check_words(self.fillers, "filler word")
        self.thresholds = thresholds or Thresholds()
        self.accept_all = False
        self.candidates: deque[Heard] = deque(maxlen=CANDIDATES_KEPT)
        """The latest phrases the grammar mapped an utterance to, scored, accepted or not (latest last)."""
        self._searches: dict[tuple[str, ...], str] = {}
        self._active = self.phrases
        self._wanted = self.phrases
        self.grammar = self._search(self.phrases)
        self._decoder.activate_search(self._searches[self.phrases])
        self._verifier = None
        if verify:
            from lookout.audio.verify import Verifier

            self._verifier = Verifier(self.phrases, self.fillers, options)
        self._speech: list[bytes] = []
        """The raw frames of the utterance: its pre-roll, then every frame up to the end decision, so a
        quiet last consonant that the voice detector calls silence is still decoded ("neck" or "next")."""
        # PocketSphinx fails on digital silence (exact zeros, as in synthetic or muted audio); a faint
        # noise floor, far below any real microphone's, makes such input decode like a real room.
        self._noise_floor = noise_floor
        self._rng = np.random.default_rng(seed)
        self._endpointer = pocketsphinx.Endpointer(
            window=endpoint_window_s, vad_mode=VAD_MODE, sample_rate=SAMPLE_RATE, frame_length=VAD_FRAME_S
        )
        self._frame_bytes: int = self._endpointer.frame_bytes
        self._recent: deque[bytes] = deque(maxlen=max(1, round(PRE_ROLL_S / self._endpointer.frame_length)))
        self._pending = b""
        self._stream_s = 0.0  # audio fed to the endpointer, in seconds
        self._clock_offset = 0.0  # clock time minus endpointer time, from the latest block

    def set_active(self, phrases: Iterable[str] | None) -> None:
        """Listen only for `phrases` from the next utterance on (None: all); unknown ones are an error."""
        wanted = self.phrases if phrases is None else tuple(normalise_phrase(p) for p in phrases)
        unknown = [p for p in wanted if p not in self.phrases]
        if unknown:
            raise AudioError(f"speech recogniser: {', '.join(map(repr, unknown))} not among its phrases")
        self._wanted = tuple(p for p in self.phrases if p in wanted)

    @property
    def active(self) -> tuple[str, ...]:
        """The phrases listened for now."""
        return self._wanted

    def _search(self, phrases: tuple[str, ...]) -> str:
        """The grammar of `phrases` plus fillers, added as a search on first use; returns its text."""
        grammar = build_grammar(phrases, self.fillers)
        if phrases not in self._searches:
            name = f"lookout{len(self._searches)}"
            try:
                self._decoder.add_jsgf_string(name, grammar)
            except (RuntimeError, ValueError) as exc:
                raise AudioError(f"speech recogniser: the command grammar was refused ({exc})") from exc
            self._searches[phrases] = name
        return grammar

    def feed(self, block: AudioBlock) -> list[Heard]:
        """Take the next block; returns the commands of the utterances that ended in it."""
        if block.sample_rate != SAMPLE_RATE:
            raise AudioError(f"speech recogniser needs {SAMPLE_RATE} Hz audio, got {block.sample_rate} Hz")
        samples = block.samples
        if self._noise_floor > 0:
            noisy = samples + self._rng.normal(0.0, self._noise_floor, samples.shape)
            samples = np.clip(noisy, -32768, 32767).astype(np.int16)
        data = self._pending + samples.tobytes()
        self._clock_offset = block.t_end - (self._stream_s + len(data) / (2 * SAMPLE_RATE))
        heard: list[Heard] = []
        n = len(data) - len(data) % self._frame_bytes
        for start in range(0, n, self._frame_bytes):
            result = self._process(data[start : start + self._frame_bytes])
            if result is not None:
                heard.append(result)
        self._pending = data[n:]
        return heard

    def finish(self) -> list[Heard]:
        """End of the stream: returns the command of an utterance still open."""
        if not self._endpointer.in_speech:
            return []
        self._endpointer.end_stream(self._pending)
        self._speech.append(self._pending)
        self._pending = b""
        result = self._end_utterance(self._stream_s)
        return [result] if result is not None else []

    def _process(self, frame: bytes) -> Heard | None:
        was_in_speech = self._endpointer.in_speech
        speech = self._endpointer.process(frame)
        self._stream_s += len(frame) / (2 * SAMPLE_RATE)
        if speech is None:
            self._recent.append(frame)
            return None
        if not was_in_speech:
            self._start_utterance()
        self._speech.append(frame)
        if self._endpointer.in_speech:
            return None
        return self._end_utterance(self._endpointer.speech_end)

    def _start_utterance(self) -> None:
        if self._wanted != self._active:  # the grammar follows the step between utterances only
            self._active = self._wanted
            self._search(self._active)
            self._decoder.activate_search(self._searches[self._active])
        self._speech = list(self._recent)
        self._recent.clear()

    def _end_utterance(self, end_s: float) -> Heard | None:
        # The whole utterance is decoded at its end: the decoder's batch CMN waits for it anyway.
        speech = b"".join(self._speech)
        self._decoder.start_utt()
        self._decoder.process_raw(speech, full_utt=True)
        self._decoder.end_utt()
        cmn = self._decoder.get_cmn(False)
        hyp = self._decoder.hyp()
        text = hyp.hypstr if hyp is not None else ""
        phrase = match_command(text.split(), self._active)
        if phrase is None:
            log.debug("utterance ending at %.2f s: %r -> nothing", end_s, text)
            return None
        heard = Heard(t=end_s + self._clock_offset, phrase=phrase, text=text)
        if self._verifier is not None:
            check = self._verifier.check(phrase, speech, cmn)
            heard = replace(heard, confidence=check.confidence, weakest_phone=check.weakest_phone,
                            phones=check.phones)  # fmt: skip
        self.candidates.append(heard)
        accepted = self.accept_all or self.thresholds.accepts(heard)
        log.debug("utterance ending at %.2f s: %r -> %s (%.2f, weakest phone %.1f, %s)", end_s, text, phrase,
                  heard.confidence, heard.weakest_phone, "accepted" if accepted else "rejected")  # fmt: skip
        return heard if accepted else None

    def _check_words(self, words: Sequence[str], what: str) -> None:
        for phrase in words:
            unknown = [w for w in phrase.split() if self._decoder.lookup_word(w) is None]
            if unknown:
                raise AudioError(
                    f"{what} {phrase!r}: {', '.join(map(repr, unknown))} not in the recogniser's dictionary"
                )


async def listen(
    microphone: Microphone, recogniser: Recogniser, accept_all: Callable[[], bool] | None = None
) -> AsyncIterator[Heard]:
    """Every command heard from the microphone, decoding off the event loop; while `accept_all()`, every
    phrase heard whatever its confidence."""
    blocks = microphone.blocks()
    try:
        async for block in blocks:
            recogniser.accept_all = accept_all() if accept_all is not None else False
            for heard in await asyncio.to_thread(recogniser.feed, block):
                yield heard
    finally:
        aclose = getattr(blocks, "aclose", None)
        if aclose is not None:
            await aclose()
    for heard in await asyncio.to_thread(recogniser.finish):
        yield heard
