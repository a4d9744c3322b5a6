"""The phrase check: pronunciations from the CMU dictionary, phoneme distance and its threshold."""

from __future__ import annotations

import pytest

from lookout.script.phrases import (
    MAX_CONFUSABLE_DISTANCE,
    MIN_PHONEME_EDITS,
    PhraseDistance,
    PhraseUse,
    normalise_phrase,
    phrase_distance,
    phrase_issues,
    pronunciations,
    unknown_words,
)


def test_normalise_lowercases_strips_punctuation_and_spaces() -> None:
    assert normalise_phrase("  Cut to BLUE!  ") == "cut to blue"
    assert normalise_phrase("that's-a  wrap.") == "that's a wrap"
    assert normalise_phrase("'quoted'") == "quoted"
    assert normalise_phrase("?!") == ""


def test_pronunciations_include_alternates_without_stress_digits() -> None:
    sounds = pronunciations("to")
    assert ("T", "UW") in sounds
    assert ("T", "IH") in sounds
    assert ("T", "AH") in sounds
    assert all(not phone[-1].isdigit() for sound in sounds for phone in sound)
    assert pronunciations("lookout next") == (
        ("L", "UH", "K", "AW", "T", "N", "EH", "K", "S", "T"),
        ("L", "UH", "K", "AW", "T", "N", "EH", "K", "S"),
    )


def test_unknown_words_are_listed_and_have_no_pronunciation() -> None:
    assert unknown_words("lookout xyzzyq next") == ["xyzzyq"]
    assert pronunciations("lookout xyzzyq") == ()
    assert phrase_distance("lookout xyzzyq", "lookout next") is None


@pytest.mark.parametrize(
    ("a", "b", "edits", "normalised"),
    [
        ("cut to blue", "cut to glue", 1, 1 / 8),  # one sound of eight
        ("ice cream", "i scream", 0, 0.0),  # spelled apart, spoken the same
        ("go", "no", 1, 1 / 2),  # far in ratio, but a single sound
        ("lookout start", "lookout stop", 2, 2 / 10),  # exactly on the threshold
    ],
)
def test_confusable_pairs_are_rejected(a: str, b: str, edits: int, normalised: float) -> None:
    distance = phrase_distance(a, b)
    assert distance is not None
    assert distance.edits == edits
    assert distance.normalised == pytest.approx(normalised)
    assert distance.confusable


@pytest.mark.parametrize(
    ("a", "b", "edits", "normalised"),
    [
        ("lookout next", "lookout again", 4, 4 / 9),
        ("lookout main", "lookout again", 2, 2 / 9),  # just above the threshold
        ("lookout go", "lookout stop", 4, 4 / 9),
        ("cut to blue", "cut to view", 2, 2 / 8),
    ],
)
def test_distinct_pairs_are_accepted(a: str, b: str, edits: int, normalised: float) -> None:
    distance = phrase_distance(a, b)
    assert distance is not None
    assert distance.edits == edits
    assert distance.normalised == pytest.approx(normalised)
    assert not distance.confusable


def test_threshold_boundary() -> None:
    assert MIN_PHONEME_EDITS == 2
    assert MAX_CONFUSABLE_DISTANCE == 0.2
    assert PhraseDistance(2, 0.2).confusable
    assert not PhraseDistance(2, 0.21).confusable
    assert PhraseDistance(1, 0.9).confusable


def test_phrase_issues_names_both_phrases_and_paths() -> None:
    uses = [
        PhraseUse("commands.next", "'next' command", "lookout next"),
        PhraseUse("scripts[0].steps[0].until.phrase", "cue phrase", "cut to blue"),
        PhraseUse("scripts[0].steps[1].until.phrase", "cue phrase", "Cut to glue"),
    ]
    [(path, message)] = phrase_issues(uses)
    assert path == "scripts[0].steps[1].until.phrase"
    assert "'cut to glue'" in message
    assert "'cut to blue'" in message
    assert "scripts[0].steps[0].until.phrase" in message


def test_same_cue_phrase_may_serve_several_steps_but_not_other_roles() -> None:
    cues = [PhraseUse(f"s[{i}]", "cue phrase", "action") for i in range(2)]
    assert phrase_issues(cues) == []
    clash = [PhraseUse("commands.next", "'next' command", "action"), *cues[:1]]
    [(path, message)] = phrase_issues(clash)
    assert path == "s[0]"
    assert "is the same as 'next' command" in message


def test_unknown_word_is_an_issue_and_skips_the_comparison() -> None:
    uses = [PhraseUse("a", "cue phrase", "lookout zzyzzq"), PhraseUse("b", "cue phrase", "lookout zzyzzr")]
    issues = phrase_issues(uses)
    assert [path for path, _ in issues] == ["a", "b"]
    assert "'zzyzzq'" in issues[0][1]
    assert "pronouncing dictionary" in issues[0][1]
