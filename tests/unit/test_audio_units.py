"""Audio pieces one at a time: grammar, phrase matching, WAV checks, device errors, speakers, Porcupine."""

from __future__ import annotations

import asyncio
import logging
import sys
import wave
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pytest

from lookout.audio import speaker as speaker_module
from lookout.audio.microphone import (
    AudioBlock,
    FakeMicrophone,
    SoundDeviceMicrophone,
    WavMicrophone,
    read_wav,
)
from lookout.audio.recogniser import Heard, build_grammar, listen, match_command, normalise_phrase
from lookout.audio.speaker import EspeakSpeaker, FakeSpeaker, announce
from lookout.errors import AudioError, DataError
from lookout.runtime.clock import FakeClock
from lookout.runtime.events import OperatorEvent
from lookout.runtime.queues import FifoChannel


def write_wav(path: Path, samples: np.ndarray, rate: int = 16000, channels: int = 1) -> Path:
    with wave.open(str(path), "wb") as out:
        out.setnchannels(channels)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(samples.astype("<i2").tobytes())
    return path


def test_grammar_puts_fillers_before_a_command_or_alone() -> None:
    grammar = build_grammar(["lookout go", "cut to blue"], ["the", "a"])
    assert "<command> = ( lookout go ) | ( cut to blue );" in grammar
    assert "<filler> = the | a;" in grammar
    assert "public <utterance> = <filler>* <command> | <filler>+;" in grammar
    assert "public <utterance> = <command>;" in build_grammar(["lookout go"], [])


def test_match_takes_the_longest_phrase_the_words_end_with() -> None:
    phrases = ["go", "lookout go", "cut to blue"]
    assert match_command(["the", "lookout", "go"], phrases) == "lookout go"
    assert match_command(["go"], phrases) == "go"
    assert match_command(["lookout", "go", "now"], phrases) is None
    assert match_command([], phrases) is None
    assert normalise_phrase("  Cut to BLUE! ") == "cut to blue"


def test_unknown_words_and_empty_phrases_are_refused() -> None:
    from lookout.audio.recogniser import PocketSphinxRecogniser

    with pytest.raises(AudioError, match="'zorblax' not in the recogniser's dictionary"):
        PocketSphinxRecogniser(["lookout zorblax"])
    with pytest.raises(AudioError, match="no command phrases"):
        PocketSphinxRecogniser(["  ", "!"])


def test_wav_format_and_missing_file_errors_name_the_file(tmp_path: Path) -> None:
    stereo = write_wav(tmp_path / "stereo.wav", np.zeros(200, np.int16), rate=44100, channels=2)
    with pytest.raises(DataError, match=r"stereo.wav: 44100 Hz, 2 channel\(s\), 16-bit; .*sox"):
        read_wav(stereo)
    with pytest.raises(DataError, match=r"nothing\.wav: no such WAV file"):
        WavMicrophone(tmp_path / "nothing.wav")
    junk = tmp_path / "junk.wav"
    junk.write_bytes(b"not a wav at all")
    with pytest.raises(DataError, match=r"junk\.wav: not a readable WAV file"):
        read_wav(junk)


async def test_wav_microphone_blocks_cover_the_file_with_sample_times(tmp_path: Path) -> None:
    samples = (np.arange(1000) % 100).astype(np.int16)
    clock = FakeClock(start=5.0)
    mic = WavMicrophone(write_wav(tmp_path / "a.wav", samples), clock, block_samples=480)
    blocks = [b async for b in mic.blocks()]
    assert [len(b.samples) for b in blocks] == [480, 480, 40]
    assert [b.t for b in blocks] == pytest.approx([5.0, 5.03, 5.06])
    assert np.array_equal(np.concatenate([b.samples for b in blocks]), samples)
    assert blocks[-1].t_end == pytest.approx(5.0 + 1000 / 16000)


async def test_a_looping_wav_microphone_plays_the_file_again_with_continuing_times(tmp_path: Path) -> None:
    samples = (np.arange(960) % 100).astype(np.int16)
    mic = WavMicrophone(write_wav(tmp_path / "a.wav", samples), FakeClock(), block_samples=480, loop=True)
    stream = mic.blocks()
    blocks = [await anext(stream) for _ in range(5)]
    await stream.aclose()  # type: ignore[attr-defined]
    assert [b.t for b in blocks] == pytest.approx([0.0, 0.03, 0.06, 0.09, 0.12])
    assert np.array_equal(blocks[2].samples, samples[:480])
    assert mic.plays == 2


async def test_wav_microphone_in_realtime_waits_for_each_block_on_the_clock(tmp_path: Path) -> None:
    clock = FakeClock()
    mic = WavMicrophone(write_wav(tmp_path / "a.wav", np.zeros(960, np.int16)), clock, realtime=True)
    stream = mic.blocks()
    first = asyncio.ensure_future(stream.__anext__())
    await clock.advance(0.02)
    assert not first.done()
    await clock.advance(0.02)
    assert (await first).t == 0.0
    await stream.aclose()


class ScriptedRecogniser:
    """Hears `phrase` in the block whose index is in `at`."""

    phrases = ("lookout go",)
    accept_all = False

    def __init__(self, at: set[int]) -> None:
        self.at, self.n, self.finished = at, 0, False

    def set_active(self, phrases: Iterable[str] | None) -> None:
        pass

    def feed(self, block: AudioBlock) -> list[Heard]:
        self.n += 1
        return [Heard(block.t_end, "lookout go", "lookout go")] if self.n - 1 in self.at else []

    def finish(self) -> list[Heard]:
        self.finished = True
        return []


async def test_listen_yields_what_the_recogniser_hears_and_passes_microphone_errors_on() -> None:
    rec = ScriptedRecogniser({1, 3})
    heard = [h async for h in listen(FakeMicrophone(np.zeros(480 * 5, np.int16), t0=2.0), rec)]
    assert [h.t for h in heard] == pytest.approx([2.06, 2.12])
    assert rec.finished
    failing = FakeMicrophone(np.zeros(480, np.int16), error=AudioError("microphone unplugged"))
    with pytest.raises(AudioError, match="unplugged"):
        _ = [h async for h in listen(failing, ScriptedRecogniser(set()))]


async def test_sound_device_microphone_errors_are_clear(monkeypatch: pytest.MonkeyPatch) -> None:
    mic = SoundDeviceMicrophone(device="no-such-device")
    try:
        import sounddevice  # noqa: F401
    except OSError:
        with pytest.raises(AudioError, match="libportaudio2"):
            await mic.blocks().__anext__()
    else:
        with pytest.raises(AudioError, match="cannot open input device 'no-such-device'"):
            await mic.blocks().__anext__()
    monkeypatch.setitem(sys.modules, "sounddevice", None)
    with pytest.raises(AudioError, match="sounddevice package is not installed"):
        await SoundDeviceMicrophone().blocks().__anext__()


async def test_espeak_speaker_never_raises_without_sound_card_or_espeak(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    speaker = EspeakSpeaker(device="no-such-output")
    caplog.set_level(logging.INFO, logger="lookout.audio.speaker")
    await speaker.say("camera lost")
    assert "say: camera lost" in caplog.text
    monkeypatch.setattr(speaker_module.shutil, "which", lambda name: None)
    await speaker.say("gimbal released")
    assert "espeak-ng is not installed" in caplog.text


async def test_espeak_renders_speech_samples() -> None:
    import shutil

    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng not installed")
    samples, rate = await EspeakSpeaker().render("lookout go")
    assert rate == 22050
    assert len(samples) > rate // 2
    assert np.abs(samples).max() > 1000


async def test_announce_says_events_at_or_above_the_severity() -> None:
    events: FifoChannel[OperatorEvent] = FifoChannel()
    for severity, text in [("info", "cue: cut to blue"), ("error", "camera lost"), ("warning", "actor lost")]:
        events.put_nowait(OperatorEvent(t=0.0, severity=severity, text=text))  # type: ignore[arg-type]
    events.close()
    speaker = FakeSpeaker()
    await announce(events, speaker, min_severity="warning")
    assert speaker.said == ["camera lost", "actor lost"]


def test_porcupine_without_a_valid_key_is_a_clear_audio_error(tmp_path: Path) -> None:
    from lookout.audio.porcupine import PorcupineRecogniser

    with pytest.raises(AudioError, match="needs a Picovoice AccessKey"):
        PorcupineRecogniser("", [tmp_path / "x.ppn"])
    with pytest.raises(AudioError, match="keyword file"):
        PorcupineRecogniser("key", [tmp_path / "x.ppn"])
    pvporcupine = pytest.importorskip("pvporcupine")
    keyword = Path(pvporcupine.KEYWORD_PATHS["computer"])
    with pytest.raises(AudioError, match="Porcupine refused to start"):
        PorcupineRecogniser("not-a-real-key", [keyword])
