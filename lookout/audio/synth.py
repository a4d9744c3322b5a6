"""Synthetic speech for tests and benchmarks: espeak-ng voices resampled by sox to microphone format."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import wave
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lookout.audio.microphone import SAMPLE_RATE, Samples, read_wav
from lookout.errors import AudioError

PAD_BEFORE_S, PAD_AFTER_S = 0.3, 0.5
"""Silence around each utterance, as a speaker leaves between commands."""


def synthesise(text: str, voice: str = "en-us", words_per_minute: int = 160) -> Samples:
    """`text` spoken by espeak-ng at 16 kHz mono 16-bit with silence around it; AudioError without tools."""
    missing = [tool for tool in ("espeak-ng", "sox") if shutil.which(tool) is None]
    if missing:
        raise AudioError(f"{' and '.join(missing)} not installed (Debian packages espeak-ng, sox)")
    with tempfile.TemporaryDirectory(prefix="lookout-speech-") as tmp:
        raw, out = Path(tmp) / "raw.wav", Path(tmp) / "out.wav"
        pad = ["pad", str(PAD_BEFORE_S), str(PAD_AFTER_S)]
        try:
            subprocess.run(
                ["espeak-ng", "-v", voice, "-s", str(words_per_minute), "-w", str(raw), "--", text],
                check=True,
                capture_output=True,
            )
            subprocess.run(  # -D: no dither, so the same text always gives the same samples
                ["sox", "-D", str(raw), "-r", str(SAMPLE_RATE), "-c", "1", "-b", "16", str(out), *pad],
                check=True,
                capture_output=True,
            )
        except subprocess.CalledProcessError as exc:
            raise AudioError(f"speech synthesis of {text!r} failed: {exc.stderr.decode().strip()}") from exc
        return read_wav(out)


def synthesise_stream(
    texts: Sequence[str], voice: str = "en-us", words_per_minute: int = 160
) -> tuple[Samples, list[float]]:
    """The texts spoken one after another; returns the samples and the time (s) each text's speech ends."""
    clips = [synthesise(text, voice, words_per_minute) for text in texts]
    ends: list[float] = []
    offset = 0
    for clip in clips:
        offset += len(clip)
        ends.append(offset / SAMPLE_RATE - PAD_AFTER_S)
    return np.concatenate(clips), ends


def write_wav(path: Path, samples: Samples) -> Path:
    """Write samples as a 16 kHz mono 16-bit WAV file."""
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(SAMPLE_RATE)
        out.writeframes(samples.astype("<i2").tobytes())
    return path
