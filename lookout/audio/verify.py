"""Confidence of a heard phrase: the phrase's own path against the best path that is not the phrase.

The command grammar maps whatever it hears to its nearest phrase. A second decode of the same utterance
settles whether it was the phrase: once with the phrase alone (after optional fillers), once with every
competitor: the phrase with one word swapped for a decoy (a dictionary word a sound away), or everyday
words alone. The confidence is the per-frame log-likelihood ratio of the two paths (x1000, in
PocketSphinx's scaled score units): above 0 the phrase beat every competitor.

The phrase's own path is then aligned phone by phone: each phone's acoustic score per frame (against the
best-scoring senone of each frame) says whether that phone was said at all; a near-miss that lacks a
sound of the phrase ("neck" for "next") leaves that phone squeezed onto noise with a poor score.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from lookout.audio.decoys import COMMON_FILLERS, decoys
from lookout.audio.microphone import SAMPLE_RATE
from lookout.errors import AudioError
from lookout.script.phrases import pronunciations, word_pronunciations

DECOYS_PER_WORD = 12
MAX_FILLERS = 28
"""PocketSphinx's grammar search loses the phrase path behind a loop of 40 or more fillers (measured)."""


def forced_grammar(phrase: str, fillers: Sequence[str]) -> str:
    """An optional filler, then exactly `phrase` (a filler loop here lets the search lose the phrase)."""
    return _jsgf([f"<filler> = {' | '.join(fillers)};", f"public <u> = [<filler>] ( {phrase} );"])


def competitor_grammar(phrase: str, fillers: Sequence[str], word_decoys: dict[str, tuple[str, ...]]) -> str:
    """Optional fillers, then the phrase with one or more words swapped for decoys; or fillers alone."""
    words = phrase.split()
    near = [[d for d in word_decoys.get(w, ()) if d != w] for w in words]
    either = [f"( {' | '.join([w, *n])} )" if n else w for w, n in zip(words, near, strict=True)]
    variants = []
    for i, decoys_i in enumerate(near):
        if decoys_i:  # the first swapped word is word i; any word after it may be swapped too
            variants.append(" ".join([*words[:i], f"( {' | '.join(decoys_i)} )", *either[i + 1 :]]))
    rules = [f"<filler> = {' | '.join(fillers)};"]
    alternatives = " | ".join(f"( {v} )" for v in variants)
    rules.append(
        f"public <u> = <filler>* ( {alternatives} ) | <filler>+;" if variants else "public <u> = <filler>+;"
    )
    return _jsgf(rules)


def _inside_a_phrase(word: str, phrases: Sequence[str]) -> bool:
    """True when `word` sounds like a piece of a phrase: a loop of such fillers could spell the phrase."""
    for sound in word_pronunciations(word):
        n = len(sound)
        for phrase in phrases:
            for whole in pronunciations(phrase):
                if any(whole[i : i + n] == sound for i in range(len(whole) - n + 1)):
                    return True
    return False


def _jsgf(rules: list[str]) -> str:
    return "\n".join(["#JSGF V1.0;", "grammar verify;", *rules]) + "\n"


@dataclass(frozen=True, slots=True)
class Check:
    """A phrase scored on an utterance: its confidence, and its phones as aligned (name, frames, score)."""

    confidence: float
    phones: tuple[tuple[str, int, int], ...] = ()

    @property
    def weakest_phone(self) -> float:
        """The lowest per-frame acoustic score of the phrase's phones (-inf: not aligned)."""
        return min((score / max(frames, 1) for _, frames, score in self.phones), default=-math.inf)


class Verifier:
    """Scores a phrase on an utterance's audio with its own decoder (the main decoder's CMN state kept)."""

    def __init__(self, phrases: Sequence[str], fillers: Sequence[str], options: dict[str, Any]) -> None:
        import pocketsphinx

        # No lattice pass: PocketSphinx's best-path rescoring can end a forced path early (partial hyp).
        self._decoder: Any = pocketsphinx.Decoder(
            lm=None, logfn=os.devnull, samprate=SAMPLE_RATE, **{**options, "bestpath": False}
        )
        known = [w for w in dict.fromkeys([*fillers, *COMMON_FILLERS]) if self._decoder.lookup_word(w)]
        self.fillers = tuple(w for w in known if not _inside_a_phrase(w, phrases))[:MAX_FILLERS]
        words = sorted({w for p in phrases for w in p.split()})
        self._decoys = {w: tuple(d for d in decoys([w], DECOYS_PER_WORD) if self._decoder.lookup_word(d))
                        for w in words}  # fmt: skip
        self._searches: dict[str, tuple[str, str]] = {}
        for i, phrase in enumerate(phrases):
            names = (f"forced{i}", f"rival{i}")
            try:
                self._decoder.add_jsgf_string(names[0], forced_grammar(phrase, self.fillers))
                self._decoder.add_jsgf_string(
                    names[1], competitor_grammar(phrase, self.fillers, self._decoys)
                )
            except (RuntimeError, ValueError) as exc:
                raise AudioError(
                    f"speech recogniser: the check grammar of {phrase!r} was refused ({exc})"
                ) from exc
            self._searches[phrase] = names

    def check(self, phrase: str, speech: bytes, cmn: str) -> Check:
        """`phrase` on the utterance: its confidence and its phones' alignment (none when not found)."""
        forced, rival = self._searches[phrase]
        own = self._score(forced, speech, cmn)
        if own is None:
            return Check(-math.inf)
        phones = self._phones(own[1], len(phrase.split()), speech, cmn)
        other = self._score(rival, speech, cmn)
        if other is None:
            return Check(math.inf, phones)
        frames = max(len(speech) // (2 * SAMPLE_RATE // 100), 1)
        return Check(1000.0 * (own[0] - other[0]) / frames, phones)

    def _score(self, search: str, speech: bytes, cmn: str) -> tuple[float, str] | None:
        decoder = self._decoder
        decoder.activate_search(search)
        self._decode(speech, cmn)
        hyp = decoder.hyp()
        if hyp is None or hyp.score <= 0:
            return None
        return math.log(hyp.score), hyp.hypstr

    def _phones(self, text: str, words: int, speech: bytes, cmn: str) -> tuple[tuple[str, int, int], ...]:
        """The phones of the last `words` words of `text` aligned on the utterance: (name, frames, score)."""
        decoder = self._decoder
        try:  # a word-level alignment first: the phone-level pass needs its segmentation
            decoder.set_align_text(text)
            self._decode(speech, cmn)
            decoder.set_alignment()
            self._decode(speech, cmn)
        except RuntimeError:  # the forced path was found, so this is not expected; counts as not confirmed
            return ()
        # An entry is only valid while its iterator is on it: read each word's phones right away.
        aligned = [
            [(p.name, p.duration, p.score) for p in w] for w in decoder.get_alignment() if w.name != "<sil>"
        ]
        return tuple(phone for word in aligned[-words:] for phone in word)

    def _decode(self, speech: bytes, cmn: str) -> None:
        decoder = self._decoder
        decoder.set_cmn(cmn)
        decoder.start_utt()
        decoder.process_raw(speech, full_utt=True)
        decoder.end_utt()
