"""Rejection pieces: decoys, the competitor grammar, thresholds, what can be heard at each step, and the
recogniser choice (Porcupine with a refused key falls back to PocketSphinx with one readable line)."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import SecretStr

from lookout.audio.choose import active_phrases, build_recogniser
from lookout.audio.decoys import decoys
from lookout.audio.recogniser import Heard, PocketSphinxRecogniser, Thresholds
from lookout.audio.verify import Check, competitor_grammar, forced_grammar
from lookout.errors import AudioError
from lookout.script.loader import load_script
from lookout.script.phrases import word_pronunciations
from lookout.settings import REPO_ROOT, AudioSettings, Settings


def test_decoys_are_one_sound_away_and_never_the_word_itself() -> None:
    near = decoys(["next"], per_word=40)
    assert near
    assert "next" not in near
    own = set(word_pronunciations("next"))
    for word in near:
        assert not own & set(word_pronunciations(word)), f"{word} sounds like next"
    assert "nest" in near


def test_the_competitor_grammar_swaps_one_word_for_a_decoy_or_has_fillers_alone() -> None:
    grammar = competitor_grammar("lookout next", ["the", "a"], {"next": ("neck", "text"), "lookout": ()})
    assert "( lookout ( neck | text ) )" in grammar
    assert "( ( neck | text ) )" not in grammar
    assert "<filler>+" in grammar
    assert "( lookout next )" not in grammar
    assert "( lookout next )" in forced_grammar("lookout next", ["the"])


def test_thresholds_per_phrase_override_the_default() -> None:
    thresholds = Thresholds(0.5, {"follow me": -0.2})
    assert thresholds.of("follow me") == -0.2
    assert thresholds.of("lookout go") == 0.5


def test_a_phrase_is_accepted_only_when_its_score_and_its_weakest_phone_both_pass() -> None:
    check = Check(0.5, (("N", 6, -90), ("EH", 10, -150), ("S", 3, -300), ("T", 9, -144)))
    assert check.weakest_phone == -100  # S: -300 over 3 frames
    assert Check(-float("inf")).weakest_phone == -float("inf")  # not aligned: nothing confirmed
    thresholds = Thresholds(0.2, {"lookout go": 0.6}, phone=-60.0)

    def heard(phrase: str, confidence: float, weakest: float) -> Heard:
        return Heard(0.0, phrase, phrase, confidence, weakest_phone=weakest)

    assert thresholds.accepts(heard("lookout next", 0.5, -50.0))
    assert not thresholds.accepts(heard("lookout next", 0.5, check.weakest_phone))
    assert not thresholds.accepts(heard("lookout next", 0.1, -50.0))
    assert not thresholds.accepts(heard("lookout go", 0.5, -50.0))  # its own calibrated threshold
    assert thresholds.accepts(Heard(0.0, "lookout go", "lookout go"))  # not scored (a keyword engine)


def test_a_cue_is_active_only_on_its_step_commands_and_calls_always() -> None:
    script = load_script(REPO_ROOT / "examples" / "user-study-park.json")
    first = active_phrases(script, "storyboard", 0)
    assert "where is the map" in first
    assert "follow me" not in first
    second = active_phrases(script, "storyboard", 1)
    assert "follow me" in second
    assert "where is the map" not in second
    for phrases in (first, second):
        assert {"lookout go", "lookout stop", "lookout storyboard", "lookout rescue"} <= set(phrases)


def test_set_active_refuses_phrases_the_recogniser_does_not_know() -> None:
    recogniser = PocketSphinxRecogniser(["lookout go", "follow me"], verify=False)
    recogniser.set_active(["lookout go"])
    assert recogniser.active == ("lookout go",)
    with pytest.raises(AudioError, match="'cut to blue'"):
        recogniser.set_active(["cut to blue"])


def test_a_refused_porcupine_key_falls_back_to_pocketsphinx_with_one_line(tmp_path: Path) -> None:
    keyword = tmp_path / "lookout-go_en_linux.ppn"
    keyword.write_bytes(b"not a real keyword file")
    audio = AudioSettings(porcupine_access_key=SecretStr("fake-key"), porcupine_keywords=[keyword])
    chosen = build_recogniser(Settings(audio=audio), ["lookout go", "lookout stop"])
    assert isinstance(chosen.recogniser, PocketSphinxRecogniser)
    assert chosen.note is not None
    assert "\n" not in chosen.note
    assert chosen.note.startswith("Porcupine")
    assert chosen.note.endswith("using PocketSphinx instead")


def test_porcupine_keywords_without_a_key_say_what_is_missing(tmp_path: Path) -> None:
    audio = AudioSettings(porcupine_keywords=[tmp_path / "x.ppn"])
    chosen = build_recogniser(Settings(audio=audio), ["lookout go"])
    assert isinstance(chosen.recogniser, PocketSphinxRecogniser)
    assert chosen.note is not None
    assert "AccessKey" in chosen.note
    assert build_recogniser(Settings(), ["lookout go"]).note is None
