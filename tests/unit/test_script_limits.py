"""Bounded cost for any script input: size, nesting depth, duplicate keys, phrase length and count.

The phrase-check tests count comparisons instead of timing them: a wrapped comparison raises at once
when it meets what must never be compared, so the old unbounded code fails fast rather than slowly.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import pytest

from lookout.cli import main
from lookout.errors import ScriptError
from lookout.script import phrases
from lookout.script.limits import (
    MAX_NESTING_DEPTH,
    MAX_PHRASE_WORDS,
    MAX_PHRASES,
    MAX_SCRIPT_BYTES,
    too_deep_at,
)
from lookout.script.loader import load_script, parse_script
from lookout.script.phrases import CHECK_BOUND, PhraseUse, phrase_issues, word_pronunciations
from tests.unit.script_support import cue, frame_step, script_data

WORDS = tuple(
    "read live the a to lead wind close record present object tear bass minute row wound "  # noqa: SIM905
    "refuse desert project either route data often tomato caramel envelope".split()
)
"""Dictionary words, most with several pronunciations (the costly case)."""


def _write(path: Path, text: str) -> str:
    path.write_text(text, encoding="utf-8")
    return str(path)


def _long_phrase(start: int, words: int = 100) -> str:
    return " ".join(WORDS[(start + i * 7) % len(WORDS)] for i in range(words))


def _issues(text: str) -> list[tuple[str, str]]:
    with pytest.raises(ScriptError) as raised:
        load_script(text)
    return raised.value.issues


def _forbid_long_comparisons(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str]]:
    """Record each phrase pair compared; fail at once on a phrase over the word limit."""
    compared: list[tuple[str, str]] = []
    clash = phrases._clash

    def checked(earlier: PhraseUse, later: PhraseUse) -> str | None:
        for use in (earlier, later):
            if len(use.phrase.split()) > MAX_PHRASE_WORDS:
                raise AssertionError(f"a {len(use.phrase.split())}-word phrase was compared")
        compared.append((earlier.phrase, later.phrase))
        return clash(earlier, later)

    monkeypatch.setattr(phrases, "_clash", checked)
    return compared


def test_two_100_word_phrases_are_refused_without_comparing_them(monkeypatch: pytest.MonkeyPatch) -> None:
    compared = _forbid_long_comparisons(monkeypatch)
    data = script_data(commands={"next": _long_phrase(0)})
    data["scripts"][0]["call_phrase"] = _long_phrase(3)
    text = json.dumps(data)
    assert 1_300 < len(text) < 2_000  # the audit's case: 1,374 bytes took 24.9 s
    issues = dict(_issues(text))
    message = f"phrase has 100 words; a phrase may have at most {MAX_PHRASE_WORDS}"
    assert issues == {"commands.next": message, "scripts[0].call_phrase": message}
    assert all(len(pair[0].split()) <= MAX_PHRASE_WORDS for pair in compared)


def test_a_phrase_over_the_character_limit_is_refused() -> None:
    data = script_data()
    data["scripts"][0]["call_phrase"] = "photographers " * 8
    assert dict(_issues(json.dumps(data))) == {
        "scripts[0].call_phrase": "phrase is 112 characters long; a phrase may have at most 100"
    }


def test_too_many_phrases_is_one_issue_and_nothing_is_compared(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(phrases, "_clash", lambda a, b: pytest.fail("phrases were compared"))
    pairs = [" ".join(pair) for pair in itertools.permutations(WORDS, 2)][:150]
    steps = [frame_step(until=cue("speech", phrase=phrase)) for phrase in pairs]
    issues = _issues(json.dumps(script_data(*steps)))
    # The four commands and the call phrase come first: the 96th cue phrase is one too many.
    assert issues == [
        (
            "scripts[0].steps[95].until.phrase",
            f"more than {MAX_PHRASES} different phrases; a script file may use at most {MAX_PHRASES}",
        )
    ]


def test_at_the_limits_the_check_stays_within_its_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    sizes: list[int] = []
    closest = phrases._closest

    def counted(a: Any, b: Any, confusable_only: bool = False) -> Any:
        sizes.append(len(a.coded) * len(b.coded))
        return closest(a, b, confusable_only)

    monkeypatch.setattr(phrases, "_closest", counted)
    # Many different 10-word phrases of words with several pronunciations each.
    cycle = itertools.cycle(itertools.combinations(WORDS, MAX_PHRASE_WORDS))
    texts = [" ".join(next(cycle)) for _ in range(MAX_PHRASES)]
    texts = [t for t in dict.fromkeys(texts) if len(t) <= 100][:MAX_PHRASES]
    uses = [PhraseUse(f"s[{i}]", "cue phrase", text) for i, text in enumerate(texts)]
    phrase_issues(uses)
    assert len(sizes) == len(texts) * (len(texts) - 1) // 2
    assert max(sizes) == phrases.MAX_PRONUNCIATIONS**2  # the costly case is reached...
    assert sum(sizes) <= CHECK_BOUND  # ...and bounded


def test_the_pronunciation_caches_are_bounded() -> None:
    assert word_pronunciations.cache_info().maxsize == 4096
    unknown = ["".join(letters) for letters in itertools.product("zqxj", repeat=7)][:5000]
    uses = [PhraseUse(f"s[{i}]", "cue phrase", " ".join(unknown[i * 10 : i * 10 + 10])) for i in range(500)]
    issues = phrase_issues(uses)
    assert len(issues) == 500
    assert word_pronunciations.cache_info().currsize <= 4096
    info = phrases._sounds.cache_info()
    assert info.maxsize is not None
    assert info.currsize <= info.maxsize


def _deep(levels: int) -> str:
    return "[" * levels + "]" * levels


def test_script_check_reports_deep_json_and_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    arrays = _write(tmp_path / "arrays.json", _deep(100_000))
    objects = _write(tmp_path / "objects.json", '{"a": ' * 10_000 + "1" + "}" * 10_000)
    good = _write(tmp_path / "good.json", json.dumps(script_data()))
    assert main(["script", "check", arrays, objects, good]) == 2
    assert capsys.readouterr().out.splitlines() == [
        f"{arrays}: $: nested deeper than {MAX_NESTING_DEPTH} levels at line 1, column 33",
        f"{objects}: $: nested deeper than {MAX_NESTING_DEPTH} levels at line 1, column 193",
        f"{good}: ok",
    ]


def test_the_depth_scan_ignores_brackets_in_strings() -> None:
    assert too_deep_at('["' + "[" * 100 + '"]') is None
    assert too_deep_at('["\\"' + "[" * 100 + '"]') is None
    assert too_deep_at(_deep(MAX_NESTING_DEPTH)) is None
    assert too_deep_at(_deep(MAX_NESTING_DEPTH + 1)) == MAX_NESTING_DEPTH


def test_deep_data_is_refused_without_recursion() -> None:
    data: list[Any] = []
    for _ in range(100_000):
        data = [data]
    with pytest.raises(ScriptError, match=f"nested deeper than {MAX_NESTING_DEPTH} levels"):
        parse_script(data)


def test_run_refuses_a_deep_script_before_opening_anything(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deep = _write(tmp_path / "deep.json", _deep(100_000))
    argv = ["run", "--script", deep, "--video", str(tmp_path / "none.mp4"), "--emulate", "--no-speech"]
    assert main(argv) == 2
    assert f"{deep}: $: nested deeper than {MAX_NESTING_DEPTH} levels" in capsys.readouterr().err


@pytest.mark.parametrize("content", ["deep", "invalid"])
def test_sim_exits_2_on_an_invalid_script(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str
) -> None:
    text = _deep(100_000) if content == "deep" else json.dumps({"lookout_script_version": 1})
    script = _write(tmp_path / "bad.json", text)
    argv = ["sim", "--video", str(tmp_path / "none.mp4"), "--script", script, "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    expected = "$: nested deeper" if content == "deep" else "name: required field is missing"
    assert f"{script}: {expected}" in err
    assert not (tmp_path / "out").exists()


def test_a_36_mb_file_is_refused_by_its_size_unparsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    fields = ",".join(f'"f{i}":{i}' for i in range(2_500_000))
    huge = _write(tmp_path / "huge.json", f'{{"lookout_script_version":1,{fields}}}')
    good = _write(tmp_path / "good.json", json.dumps(script_data()))
    size = Path(huge).stat().st_size
    assert size > 36_000_000

    real_loads = json.loads

    def bounded_loads(text: str, **kwargs: Any) -> Any:
        if len(text) > MAX_SCRIPT_BYTES:
            raise AssertionError("a file over the size limit was parsed")
        return real_loads(text, **kwargs)

    monkeypatch.setattr(json, "loads", bounded_loads)
    assert main(["script", "check", huge, good]) == 2
    assert capsys.readouterr().out.splitlines() == [
        f"{huge}: $: the file is {size:,} bytes; a script file may have at most {MAX_SCRIPT_BYTES:,}",
        f"{good}: ok",
    ]
    with pytest.raises(ScriptError, match="a script file may have at most"):
        load_script("[" + " " * MAX_SCRIPT_BYTES + "]")


def test_duplicate_keys_are_named_with_their_paths() -> None:
    text = json.dumps(script_data(frame_step()))
    text = text.replace('"name": "test"', '"name": "test", "name": "other"', 1)
    text = text.replace('"type": "frame"', '"type": "frame", "type": "frame"', 1)
    assert _issues(text) == [
        (
            "name",
            "duplicate key 'name': a key may appear once in an object (only the last value would count)",
        ),
        (
            "scripts[0].steps[0].behavior.type",
            "duplicate key 'type': a key may appear once in an object (only the last value would count)",
        ),
    ]


def test_version_given_as_a_string_says_so() -> None:
    data = script_data()
    data["lookout_script_version"] = "1"
    assert _issues(json.dumps(data)) == [
        (
            "lookout_script_version",
            "the version must be the number 1, not a string ('1'): write \"lookout_script_version\": 1",
        )
    ]
    data["lookout_script_version"] = 2
    assert _issues(json.dumps(data)) == [
        ("lookout_script_version", "unsupported script version 2; this LookOut reads version 1")
    ]


def test_a_file_with_many_problems_lists_the_first_hundred(tmp_path: Path) -> None:
    data = script_data(**{f"extra{i}": i for i in range(250)})
    issues = _issues(json.dumps(data))
    assert len(issues) == 101
    assert issues[-1] == ("$", "... and 150 more problems")
