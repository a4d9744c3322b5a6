"""Decoy words: dictionary words one sound away from a command word, so near-misses have a better match.

Speech that is not a command must have somewhere to go in the grammar. Filler words catch everyday
speech; decoys give near-misses a better match than the command in the check's competitor grammar
(`lookout/audio/verify.py`): `next` gets `hext`, `nixed`, `nest`, ... (`neck`, two sounds away, is no decoy).
Decoys come from the CMU dictionary by phoneme edits, for any script's phrases.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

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


def _one_edit(phones: Pronunciation) -> list[list[Pronunciation]]:
    """Every sequence one phoneme from `phones`, grouped by position: substitutions, deletion, insertions."""
    n = len(phones)
    groups: list[list[Pronunciation]] = []
    for i in range(n + 1):
        group: list[Pronunciation] = []
        if i < n:
            group += [(*phones[:i], p, *phones[i + 1 :]) for p in PHONES if p != phones[i]]
            if n > 1:
                group.append((*phones[:i], *phones[i + 1 :]))
        group += [(*phones[:i], p, *phones[i:]) for p in PHONES]
        groups.append(group)
    return groups


def decoys(words: Sequence[str], per_word: int = 16) -> tuple[str, ...]:
    """Per word, up to `per_word` dictionary words one phoneme away, each a different sound, taken in turn
    from each position of the word (substitutions first); none sounds like one of `words`."""
    table = _by_sound()
    own_sounds = {p for w in words for p in word_pronunciations(w)}
    found: list[str] = []
    for word in dict.fromkeys(words):
        queues: list[list[str]] = []
        for sound in word_pronunciations(word):
            for group in _one_edit(sound):
                names = [
                    min(table[v], key=lambda w: (len(w), w))
                    for v in group
                    if v in table and v not in own_sounds
                ]
                queues.append(names)
        chosen: list[str] = []
        while len(chosen) < per_word and any(queues):
            for queue in queues:
                if queue and len(chosen) < per_word:
                    name = queue.pop(0)
                    if name not in chosen and name not in found and name not in words:
                        chosen.append(name)
        found += chosen
    return tuple(found)
