"""Decoy words: dictionary words one sound away from a command word, so near-misses have a better match.

Speech that is not a command must have somewhere to go in the grammar. Filler words catch everyday
speech; decoys catch near-misses: "lookout neck" decodes as `lookout neck` (a decoy), not as the command
`lookout next`. Decoys come from the CMU dictionary by phoneme edits, for any script's phrases.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence

from lookout.script.phrases import Pronunciation, _dictionary, word_pronunciations

PHONES: tuple[str, ...] = (
    "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G", "HH", "IH",
    "IY", "JH", "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T", "TH", "UH", "UW", "V",
    "W", "Y", "Z", "ZH",
)  # fmt: skip
"""The dictionary's 39 phonemes."""

COMMON_FILLERS: tuple[str, ...] = (
    "okay", "one", "more", "from", "we", "are", "on", "this", "can", "get", "so", "now", "there", "here",
    "what", "where", "with", "your", "her", "him", "his", "she", "he", "they", "do", "take", "back",
    "good", "right", "left", "little", "bit", "up", "down", "just", "all", "yes", "no", "time", "please",
    "let's", "be", "was", "a", "an", "but", "if", "or", "by", "see", "have", "not", "make", "car",
    "shot", "light", "sound", "set", "mark", "line", "door", "card", "slow", "fast", "sky",
)  # fmt: skip
"""Frequent words over many sound shapes: a loop of them absorbs everyday speech."""


@functools.cache
def _by_sound() -> dict[Pronunciation, tuple[str, ...]]:
    lines, _ = _dictionary()
    table: dict[Pronunciation, list[str]] = {}
    for line in lines:
        entry, _, rest = line.partition(" ")
        word = entry.split("(", 1)[0].lower()
        if not word.isalpha() or len(word) < 2:
            continue
        phones = tuple(p.rstrip("012") for p in rest.split("#", 1)[0].split())
        names = table.setdefault(phones, [])
        if word not in names:
            names.append(word)
    return {k: tuple(v) for k, v in table.items()}


def _one_edit(phones: Pronunciation) -> Iterable[Pronunciation]:
    n = len(phones)
    for i in range(n + 1):
        for p in PHONES:
            yield (*phones[:i], p, *phones[i:])  # insertion
            if i < n and p != phones[i]:
                yield (*phones[:i], p, *phones[i + 1 :])  # substitution
        if i < n and n > 1:
            yield phones[:i] + phones[i + 1 :]  # deletion


def decoys(words: Sequence[str], per_word: int = 12) -> tuple[str, ...]:
    """Dictionary words one phoneme from one of `words` (and sounding like none of them), shortest first."""
    table = _by_sound()
    own = set(words)
    own_sounds = {p for w in words for p in word_pronunciations(w)}
    found: list[str] = []
    for word in dict.fromkeys(words):
        near: set[str] = set()
        for sound in word_pronunciations(word):
            for variant in _one_edit(sound):
                if variant not in own_sounds:
                    near.update(w for w in table.get(variant, ()) if w not in own)
        homophones = {w for s in word_pronunciations(word) for w in table.get(s, ())}
        chosen = sorted(near - homophones, key=lambda w: (len(w), w))[:per_word]
        found += [w for w in chosen if w not in found]
    return tuple(found)
