"""Speech in a rehearsal: `--say SECONDS=PHRASE` and `--wav FILE` mixed into one sim-time track, heard
through the real recogniser as the simulation reaches each moment."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lookout.audio.microphone import BLOCK_SAMPLES, SAMPLE_RATE, AudioBlock, Samples, read_wav
from lookout.audio.recogniser import Heard, Recogniser, normalise_phrase
from lookout.errors import ConfigError

Said = tuple[float, str]
"""(seconds into the footage, phrase) from one --say flag."""


def parse_say(values: Sequence[str]) -> tuple[Said, ...]:
    """`SECONDS=PHRASE` flags, in time order; ConfigError naming the bad flag."""
    said: list[Said] = []
    for value in values:
        seconds, sep, phrase = value.partition("=")
        try:
            t = float(seconds)
        except ValueError:
            t = float("nan")
        if not sep or not phrase.strip() or not t >= 0.0:
            raise ConfigError(f"--say {value!r}: expected SECONDS=PHRASE, e.g. --say 12.5='follow me'")
        said.append((t, phrase.strip()))
    return tuple(sorted(said))


def speech_track(said: Sequence[Said], wav: Path | None, voice: str = "en-us") -> Samples:
    """One 16 kHz track from t = 0: the WAV file, with each phrase synthesised (espeak-ng) at its time."""
    from lookout.audio.synth import synthesise

    track = read_wav(wav) if wav is not None else np.zeros(0, np.int16)
    clips = [(round(t * SAMPLE_RATE), synthesise(phrase, voice)) for t, phrase in said]
    end = max([len(track), *(start + len(clip) for start, clip in clips)])
    mixed = np.zeros(end, np.int32)
    mixed[: len(track)] += track
    for start, clip in clips:
        mixed[start : start + len(clip)] += clip
    return np.clip(mixed, -32768, 32767).astype(np.int16)


class SpeechTrack:
    """Feeds the track to a recogniser up to each sim time asked for; returns what it heard meanwhile."""

    def __init__(self, samples: Samples, recogniser: Recogniser) -> None:
        self._samples = samples
        self._recogniser = recogniser
        self._fed = 0
        self._finished = False

    def heard_until(self, t: float) -> list[Heard]:
        """The phrases whose utterances ended by sim time `t` (s), each once."""
        heard: list[Heard] = []
        stop = min(len(self._samples), round(t * SAMPLE_RATE))
        while self._fed + BLOCK_SAMPLES <= stop:
            block = self._samples[self._fed : self._fed + BLOCK_SAMPLES]
            heard += self._recogniser.feed(AudioBlock(self._fed / SAMPLE_RATE, block))
            self._fed += BLOCK_SAMPLES
        if stop >= len(self._samples) and not self._finished:
            if self._fed < len(self._samples):
                heard += self._recogniser.feed(
                    AudioBlock(self._fed / SAMPLE_RATE, self._samples[self._fed :])
                )
                self._fed = len(self._samples)
            heard += self._recogniser.finish()
            self._finished = True
        return heard


def build_speech(
    phrases: Sequence[str], said: Sequence[Said], wav: Path | None, voice: str = "en-us"
) -> SpeechTrack | None:
    """The rehearsal's speech through PocketSphinx with the script's phrases; None without --say or --wav."""
    if not said and wav is None:
        return None
    from lookout.audio.recogniser import PocketSphinxRecogniser

    unknown = sorted({normalise_phrase(p) for _, p in said} - {normalise_phrase(p) for p in phrases})
    if unknown:
        listed = ", ".join(repr(p) for p in unknown)
        raise ConfigError(f"--say {listed}: not a phrase of the script (it listens for {', '.join(phrases)})")
    return SpeechTrack(speech_track(said, wav, voice), PocketSphinxRecogniser(phrases))
