"""Real speech through the real recogniser: espeak-ng voices rendered at test time, fed as one WAV stream."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from lookout.audio.microphone import SAMPLE_RATE, WavMicrophone, read_wav
from lookout.audio.recogniser import Heard, PocketSphinxRecogniser, listen
from lookout.audio.synth import synthesise_stream, write_wav
from lookout.cli import main
from lookout.runtime.clock import FakeClock

COMMANDS = ["lookout go", "lookout next", "cut to blue", "lookout stop", "lookout main", "lookout again"]
NEAR_MISSES = ["look at me", "cut the glue", "the weather is nice today", "cut it out"]
WARM_UP = "testing the microphone"  # a live stream never starts cold: the cepstral mean adapts first


@pytest.fixture(scope="module")
def speech_tools() -> None:
    """espeak-ng and sox (scripts/debian-packages.txt); fail under CI, skip elsewhere when missing."""
    missing = [tool for tool in ("espeak-ng", "sox") if shutil.which(tool) is None]
    if missing:
        message = f"{', '.join(missing)} not installed (see scripts/debian-packages.txt)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)


def write_stream(texts: list[str], voice: str, wpm: int, folder: Path) -> tuple[Path, list[float]]:
    """One WAV of the texts in a row; returns it and the time each text's speech ends."""
    samples, ends = synthesise_stream(texts, voice, wpm)
    return write_wav(folder / f"stream_{voice}_{wpm}.wav", samples), ends


async def heard_in(path: Path, phrases: list[str]) -> list[Heard]:
    recogniser = PocketSphinxRecogniser(phrases)
    return [h async for h in listen(WavMicrophone(path, FakeClock()), recogniser)]


# What each espeak-ng voice at 160 wpm gets through the confidence check (measured; docs/benchmarks.md
# "Speech"): synthetic voices are harder than natural ones, en-us the hardest.
HEARD = {
    "en-gb-x-rp": COMMANDS,
    "en-us+f3": [c for c in COMMANDS if c != "lookout main"],
    "en-us": ["lookout go", "lookout stop", "lookout again"],
}
SILENT = {
    "en-gb-x-rp": NEAR_MISSES,
    "en-us+f3": ["look at me", "the weather is nice today", "cut it out"],
    "en-us": NEAR_MISSES,
}


@pytest.mark.usefixtures("speech_tools")
@pytest.mark.parametrize("voice", sorted(HEARD))
async def test_commands_are_heard_once_at_the_end_of_their_utterance(voice: str, tmp_path: Path) -> None:
    path, ends = write_stream([WARM_UP, *HEARD[voice]], voice, 160, tmp_path)
    heard = await heard_in(path, COMMANDS)
    assert [h.phrase for h in heard] == HEARD[voice]
    for h, end in zip(heard, ends[1:], strict=True):
        # The voice detector (its most aggressive mode) calls espeak's quiet last consonant silence.
        assert end - 0.45 <= h.t <= end + 0.6, (h, end)


@pytest.mark.usefixtures("speech_tools")
@pytest.mark.parametrize("voice", sorted(SILENT))
async def test_near_misses_are_not_taken_for_commands(voice: str, tmp_path: Path) -> None:
    path, _ = write_stream([WARM_UP, *SILENT[voice]], voice, 160, tmp_path)
    assert await heard_in(path, COMMANDS) == []


@pytest.mark.usefixtures("speech_tools")
def test_cli_listen_prints_each_phrase_with_its_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    texts = [WARM_UP, "cut to blue", "look at me", "lookout go"]
    path, ends = write_stream(texts, "en-gb-x-rp", 160, tmp_path)
    argv = ["speech", "listen", "--wav", str(path), "--phrase", "lookout go", "--phrase", "cut to blue"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(maxsplit=1)[1] for line in lines] == ["cut to blue", "lookout go"]
    times = [float(line.split()[0]) for line in lines]
    assert times[0] == pytest.approx(ends[1], abs=0.6)
    assert times[1] == pytest.approx(ends[3], abs=0.6)


@pytest.mark.usefixtures("speech_tools")
def test_cli_say_writes_speech_the_recogniser_understands(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    said = tmp_path / "said.wav"
    assert main(["speech", "say", "--wav-out", str(said), "lookout", "stop"]) == 0
    samples = read_wav(said)
    assert len(samples) > SAMPLE_RATE // 2
    assert np.abs(samples).max() > 1000
    assert "wrote" in capsys.readouterr().out


@pytest.mark.usefixtures("speech_tools")
async def test_a_long_take_keeps_only_the_latest_scored_utterances(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from lookout.audio import recogniser as module

    monkeypatch.setattr(module, "CANDIDATES_KEPT", 2)
    path, _ = write_stream(
        [WARM_UP, "lookout go", "lookout stop", "lookout again"], "en-gb-x-rp", 160, tmp_path
    )
    recogniser = PocketSphinxRecogniser(COMMANDS)
    heard = [h async for h in listen(WavMicrophone(path, FakeClock()), recogniser)]
    assert [h.phrase for h in heard] == ["lookout go", "lookout stop", "lookout again"]
    assert [c.phrase for c in recogniser.candidates] == ["lookout stop", "lookout again"], "the latest two"
