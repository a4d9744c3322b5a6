"""Spoken phrases: normalisation, pronunciation from the CMU dictionary, and the confusability check.

Two phrases are too alike to tell apart by ear when their pronunciations are close, whatever their
spelling ("ice cream" and "I scream" are one phoneme string). Each word is looked up in the CMU
pronouncing dictionary that ships inside the `pocketsphinx` wheel, with every alternate pronunciation
("to", "to(2)", "to(3)"); stress digits are dropped. Two phoneme sequences are compared by their
Levenshtein distance (edits) and that distance normalised by the longer sequence's length; two phrases
are confusable when any pair of their pronunciations is, and a pair is confusable when

* fewer than MIN_PHONEME_EDITS phonemes differ (a single changed sound is never enough), or
* the normalised distance is at most MAX_CONFUSABLE_DISTANCE: no more than one phoneme in five
  differs.

So "cut to blue" / "cut to glue" (1 edit of 8, 0.125) and "go" / "no" (1 of 2) are rejected, as is
"lookout start" / "lookout stop" (2 of 10, exactly 0.20); "lookout main" / "lookout again" (2 of 9,
0.22) and "lookout next" / "lookout again" (4 of 9, 0.44) are accepted.

The check costs at most MAX_PHRASES * (MAX_PHRASES - 1) / 2 phrase pairs of at most MAX_PRONUNCIATIONS
squared pronunciation pairs (CHECK_BOUND), each a Levenshtein distance of a few dozen phonemes at most,
computed by rapidfuzz in C and only up to the edits that could still be confusable: phrases are short
(lookout.script.limits), pronunciations are computed once per phrase, and the caches are bounded.
"""

from __future__ import annotations

import functools
import itertools
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from rapidfuzz.distance import Levenshtein
from rapidfuzz.process import cdist

from lookout.errors import ConfigError
from lookout.script.limits import MAX_PHRASE_CHARS, MAX_PHRASE_WORDS, MAX_PHRASES

MAX_CONFUSABLE_DISTANCE = 0.2
"""Phrases whose phoneme edits over the longer length are at most this are too alike."""

MIN_PHONEME_EDITS = 2
"""Phrases fewer than this many phoneme edits apart are too alike, however long they are."""

MAX_PRONUNCIATIONS = 32
"""At most this many alternate pronunciations of one phrase are compared (the first ones)."""

CHECK_BOUND = MAX_PHRASES * (MAX_PHRASES - 1) // 2 * MAX_PRONUNCIATIONS**2
"""The most pronunciation pairs one phrase check compares."""

_SEPARATORS = re.compile(r"[^a-z0-9']+")

Pronunciation = tuple[str, ...]


def normalise_phrase(text: str) -> str:
    """The phrase as the recogniser sees it: lower case, punctuation to spaces, single spaces."""
    words = _SEPARATORS.sub(" ", text.lower()).split()
    return " ".join(word.strip("'") for word in words if word.strip("'"))


def dictionary_path() -> Path:
    """The CMU pronouncing dictionary inside the pocketsphinx wheel."""
    try:
        import pocketsphinx
    except ImportError as exc:  # pragma: no cover - pocketsphinx is a base dependency
        raise ConfigError("pocketsphinx is not installed; it carries the pronouncing dictionary") from exc
    return Path(pocketsphinx.get_model_path()) / "en-us" / "cmudict-en-us.dict"


@functools.cache
def _dictionary() -> tuple[list[str], dict[str, int]]:
    """The dictionary's lines and, for each entry ("word" or "word(2)"), its line number; read once."""
    path = dictionary_path()
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise ConfigError(f"cannot read the pronouncing dictionary {path}: {exc}") from exc
    return lines, dict(
        zip((line.partition(" ")[0].lower() for line in lines), range(len(lines)), strict=True)
    )


@functools.lru_cache(maxsize=4096)
def word_pronunciations(word: str) -> tuple[Pronunciation, ...]:
    """Every pronunciation of one lower-case word (alternates "word(2)"... included, no stress digits)."""
    lines, index = _dictionary()
    found: list[Pronunciation] = []
    entry, alternate = word, 1
    while entry in index:
        phones = tuple(phone.rstrip("012") for phone in lines[index[entry]].split("#", 1)[0].split()[1:])
        if phones and phones not in found:
            found.append(phones)
        alternate += 1
        entry = f"{word}({alternate})"
    return tuple(found)


def unknown_words(phrase: str) -> list[str]:
    """The words of `phrase` the pronouncing dictionary does not know, in order."""
    return [word for word in normalise_phrase(phrase).split() if not word_pronunciations(word)]


def pronunciations(phrase: str) -> tuple[Pronunciation, ...]:
    """Every phoneme sequence `phrase` may be spoken as (up to MAX_PRONUNCIATIONS); () for unknown words."""
    return _sounds(normalise_phrase(phrase)).phones


def within_limits(phrase: str) -> bool:
    """True when `phrase` is short enough to check (MAX_PHRASE_CHARS, MAX_PHRASE_WORDS)."""
    return len(phrase) <= MAX_PHRASE_CHARS and len(normalise_phrase(phrase).split()) <= MAX_PHRASE_WORDS


@dataclass(frozen=True, slots=True)
class _Sounds:
    """A phrase's pronunciations, as phoneme tuples and as one character per phoneme (for rapidfuzz)."""

    phones: tuple[Pronunciation, ...]
    coded: tuple[str, ...]
    lengths: NDArray[np.int32]


_PHONE_CODES: dict[str, str] = {}
"""One character per phoneme; bounded by the dictionary's phoneme set."""


def _code(phones: Pronunciation) -> str:
    # Printable ASCII first: rapidfuzz is fastest on one-byte characters.
    return "".join(_PHONE_CODES.setdefault(p, chr(0x21 + len(_PHONE_CODES))) for p in phones)


@functools.lru_cache(maxsize=1024)
def _sounds(phrase: str) -> _Sounds:
    """The pronunciations of a normalised phrase, computed once (bounded cache)."""
    words = phrase.split()
    sounds = [word_pronunciations(word) for word in words[: MAX_PHRASE_WORDS + 1]]
    if not sounds or len(words) > MAX_PHRASE_WORDS or not all(sounds):
        return _Sounds((), (), np.zeros(0, dtype=np.int32))
    combos = itertools.islice(itertools.product(*sounds), MAX_PRONUNCIATIONS)
    phones = tuple(dict.fromkeys(tuple(itertools.chain.from_iterable(combo)) for combo in combos))
    lengths = np.array([len(p) for p in phones], dtype=np.int32)
    return _Sounds(phones, tuple(_code(p) for p in phones), lengths)


@dataclass(frozen=True, slots=True)
class PhraseDistance:
    """The closest pronunciations of two phrases: phoneme edits and edits over the longer length."""

    edits: int
    normalised: float

    @property
    def confusable(self) -> bool:
        """True when the two phrases are too alike to tell apart by ear (see the module docstring)."""
        return self.edits < MIN_PHONEME_EDITS or self.normalised <= MAX_CONFUSABLE_DISTANCE + 1e-9


def phrase_distance(a: str, b: str) -> PhraseDistance | None:
    """The distance between the closest pronunciations of `a` and `b`; None when a word is unknown."""
    return _closest(_sounds(normalise_phrase(a)), _sounds(normalise_phrase(b)))


def _closest(a: _Sounds, b: _Sounds, confusable_only: bool = False) -> PhraseDistance | None:
    """The closest pair of pronunciations by (edits over the longer length, edits); len(a) * len(b) pairs.

    With `confusable_only`, the closest confusable pair or None: distances are computed only up to
    the most edits a confusable pair of these lengths can have, which is much faster.
    """
    if not a.coded or not b.coded:
        return None
    longest = int(max(a.lengths.max(), b.lengths.max()))
    cutoff = (
        max(MIN_PHONEME_EDITS - 1, int(MAX_CONFUSABLE_DISTANCE * longest + 1e-9)) if confusable_only else None
    )
    edits = cdist(
        a.coded, b.coded, scorer=Levenshtein.distance, score_cutoff=cutoff, dtype=np.int32, workers=1
    )
    normalised = edits / np.maximum(np.maximum.outer(a.lengths, b.lengths), 1)
    if confusable_only:
        confusable = (edits < MIN_PHONEME_EDITS) | (normalised <= MAX_CONFUSABLE_DISTANCE + 1e-9)
        if not confusable.any():
            return None
        normalised = np.where(confusable, normalised, np.inf)
    best = normalised.min()
    return PhraseDistance(int(edits[normalised == best].min()), float(best))


@dataclass(frozen=True, slots=True)
class PhraseUse:
    """A phrase where a script file uses it: its JSON path, its role and its text."""

    path: str
    role: str
    phrase: str


def phrase_issues(uses: Sequence[PhraseUse]) -> list[tuple[str, str]]:
    """(json_path, message) for every unknown word and every pair of uses too alike to tell apart.

    The same cue phrase may serve several steps (only the current step's cue is listened for); any
    other repeat, and any two different phrases that sound too alike, is an error reported at the
    later use and naming the earlier one. Phrases over the length limits are left out (the model
    reports them); past MAX_PHRASES different phrases, that is the last issue and none are compared.
    """
    issues: list[tuple[int, str, str]] = []
    uses_of: dict[str, list[tuple[int, PhraseUse]]] = {}
    first_not_cue: dict[str, PhraseUse] = {}
    for index, use in enumerate(uses):
        if not within_limits(use.phrase):
            continue
        phrase = normalise_phrase(use.phrase)
        missing = unknown_words(phrase)
        if missing:
            listed = ", ".join(repr(word) for word in missing)
            issues.append(
                (
                    index,
                    use.path,
                    f"{'word' if len(missing) == 1 else 'words'} {listed} of {use.role} '{phrase}' "
                    "not in the pronouncing dictionary; spell it as common English words",
                )
            )
            continue
        if phrase not in uses_of and len(uses_of) == MAX_PHRASES:
            message = (
                f"more than {MAX_PHRASES} different phrases; a script file may use at most {MAX_PHRASES}"
            )
            return [(path, text) for _, path, text in sorted(issues)] + [(use.path, message)]
        same = uses_of.setdefault(phrase, [])
        earlier = first_not_cue.get(phrase) if use.role == "cue phrase" else (same[0][1] if same else None)
        if earlier is not None:
            issues.append(
                (index, use.path, f"{use.role} '{phrase}' is the same as {earlier.role} at {earlier.path}")
            )
        same.append((index, use))
        if use.role != "cue phrase":
            first_not_cue.setdefault(phrase, use)
    groups = list(uses_of.values())
    for position, group in enumerate(groups):
        for before in groups[:position]:
            clash = _clash(before[0][1], group[0][1])
            if clash:
                issues.extend((index, use.path, clash) for index, use in group)
    return [(path, message) for _, path, message in sorted(issues)]


def _clash(earlier: PhraseUse, later: PhraseUse) -> str | None:
    a, b = normalise_phrase(earlier.phrase), normalise_phrase(later.phrase)
    distance = _closest(_sounds(a), _sounds(b), confusable_only=True)
    if distance is None:
        return None
    return (
        f"{later.role} '{b}' sounds too much like {earlier.role} '{a}' at {earlier.path} "
        f"({distance.edits} phoneme edit{'' if distance.edits == 1 else 's'}, "
        f"distance {distance.normalised:.2f}; need at least {MIN_PHONEME_EDITS} edits "
        f"and a distance above {MAX_CONFUSABLE_DISTANCE:.2f})"
    )
