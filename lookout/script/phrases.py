"""Spoken phrases: normalisation, pronunciation from the CMU dictionary, and the confusability check.

Two phrases are too alike to tell apart by ear when their pronunciations are close, whatever their
spelling ("ice cream" and "I scream" are one phoneme string). Each word is looked up in the CMU
pronouncing dictionary that ships inside the `pocketsphinx` wheel, with every alternate pronunciation
("to", "to(2)", "to(3)"); stress digits are dropped. The distance between two phrases is the smallest
Levenshtein distance between any pair of their phoneme sequences, and that distance normalised by the
longer sequence's length. A pair is confusable when

* fewer than MIN_PHONEME_EDITS phonemes differ (a single changed sound is never enough), or
* the normalised distance is at most MAX_CONFUSABLE_DISTANCE: no more than one phoneme in five
  differs.

So "cut to blue" / "cut to glue" (1 edit of 8, 0.125) and "go" / "no" (1 of 2) are rejected, as is
"lookout start" / "lookout stop" (2 of 10, exactly 0.20); "lookout main" / "lookout again" (2 of 9,
0.22) and "lookout next" / "lookout again" (4 of 9, 0.44) are accepted.
"""

from __future__ import annotations

import functools
import itertools
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from lookout.errors import ConfigError

MAX_CONFUSABLE_DISTANCE = 0.2
"""Phrases whose phoneme edits over the longer length are at most this are too alike."""

MIN_PHONEME_EDITS = 2
"""Phrases fewer than this many phoneme edits apart are too alike, however long they are."""

MAX_PRONUNCIATIONS = 32
"""At most this many alternate pronunciations of one phrase are compared (the first ones)."""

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


@functools.cache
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
    sounds = [word_pronunciations(word) for word in normalise_phrase(phrase).split()]
    if not sounds or not all(sounds):
        return ()
    combos = itertools.islice(itertools.product(*sounds), MAX_PRONUNCIATIONS)
    return tuple(tuple(itertools.chain.from_iterable(combo)) for combo in combos)


def edit_distance(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two phoneme sequences (unit insert, delete, substitute)."""
    previous = list(range(len(b) + 1))
    for i, phone_a in enumerate(a, start=1):
        current = [i]
        for j, phone_b in enumerate(b, start=1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (phone_a != phone_b)))
        previous = current
    return previous[-1]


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
    sounds_a, sounds_b = pronunciations(a), pronunciations(b)
    if not sounds_a or not sounds_b:
        return None
    best: PhraseDistance | None = None
    for pa, pb in itertools.product(sounds_a, sounds_b):
        edits = edit_distance(pa, pb)
        normalised = edits / max(len(pa), len(pb), 1)
        if best is None or (normalised, edits) < (best.normalised, best.edits):
            best = PhraseDistance(edits, normalised)
    return best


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
    later use and naming the earlier one.
    """
    issues: list[tuple[str, str]] = []
    checked: list[PhraseUse] = []
    for use in uses:
        phrase = normalise_phrase(use.phrase)
        missing = unknown_words(phrase)
        if missing:
            listed = ", ".join(repr(word) for word in missing)
            issues.append(
                (
                    use.path,
                    f"{'word' if len(missing) == 1 else 'words'} {listed} of {use.role} '{phrase}' "
                    "not in the pronouncing dictionary; spell it as common English words",
                )
            )
            continue
        for earlier in checked:
            message = _clash(earlier, use)
            if message:
                issues.append((use.path, message))
        checked.append(use)
    return issues


def _clash(earlier: PhraseUse, later: PhraseUse) -> str | None:
    a, b = normalise_phrase(earlier.phrase), normalise_phrase(later.phrase)
    if a == b:
        if earlier.role == later.role == "cue phrase":
            return None
        return f"{later.role} '{b}' is the same as {earlier.role} at {earlier.path}"
    distance = phrase_distance(a, b)
    if distance is None or not distance.confusable:
        return None
    return (
        f"{later.role} '{b}' sounds too much like {earlier.role} '{a}' at {earlier.path} "
        f"({distance.edits} phoneme edit{'' if distance.edits == 1 else 's'}, "
        f"distance {distance.normalised:.2f}; need at least {MIN_PHONEME_EDITS} edits "
        f"and a distance above {MAX_CONFUSABLE_DISTANCE:.2f})"
    )
