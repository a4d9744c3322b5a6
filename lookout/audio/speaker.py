"""Speech feedback: the Speaker interface, espeak-ng through the sound card (or the log), and a fake."""

from __future__ import annotations

import asyncio
import io
import logging
import shutil
import wave
from collections.abc import AsyncIterable
from typing import Protocol

import numpy as np

from lookout.audio.microphone import import_sounddevice
from lookout.errors import AudioError
from lookout.runtime.events import OperatorEvent, Severity

log = logging.getLogger(__name__)


class Speaker(Protocol):
    """Says short texts to the operator, one at a time."""

    async def say(self, text: str) -> None:
        """Say `text`; returns when it has been said (or logged); never raises for missing hardware."""
        ...


class EspeakSpeaker:
    """espeak-ng renders a WAV, played on the output device if there is one; else the text is logged."""

    def __init__(self, voice: str = "en-us", words_per_minute: int = 160, device: int | str | None = None):
        self.voice = voice
        self.words_per_minute = words_per_minute
        self.device = device
        self._lock = asyncio.Lock()
        self._warned: set[str] = set()

    async def say(self, text: str) -> None:
        """Say `text` aloud, or log it when espeak-ng or the sound card is missing."""
        async with self._lock:
            log.info("say: %s", text)
            try:
                samples, rate = await self.render(text)
                await asyncio.to_thread(self._play, samples, rate)
            except AudioError as exc:
                self._warn_once(str(exc))

    async def render(self, text: str) -> tuple[np.ndarray, int]:
        """The spoken `text` as int16 samples and their rate; AudioError when espeak-ng fails."""
        exe = shutil.which("espeak-ng")
        if exe is None:
            raise AudioError("espeak-ng is not installed (Debian package espeak-ng); speech is only logged")
        args = [exe, "-v", self.voice, "-s", str(self.words_per_minute), "--stdout", "--", text]
        proc = await asyncio.create_subprocess_exec(
            *args, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE
        )
        out, err = await proc.communicate()
        if proc.returncode != 0 or not out:
            raise AudioError(f"espeak-ng failed ({proc.returncode}): {err.decode(errors='replace').strip()}")
        return _decode_wav(out)

    def _play(self, samples: np.ndarray, rate: int) -> None:
        sd = import_sounddevice()
        try:
            sd.play(samples, samplerate=rate, device=self.device, blocking=True)
        except Exception as exc:  # PortAudioError when there is no output device
            raise AudioError(f"cannot play speech on {self.device or 'the default output'}: {exc}") from exc

    def _warn_once(self, message: str) -> None:
        if message not in self._warned:
            self._warned.add(message)
            log.warning("%s", message)


class FakeSpeaker:
    """Records what it was asked to say."""

    def __init__(self) -> None:
        self.said: list[str] = []

    async def say(self, text: str) -> None:
        """Record `text`."""
        self.said.append(text)


async def announce(
    events: AsyncIterable[OperatorEvent], speaker: Speaker, min_severity: Severity = "info"
) -> None:
    """Say every event at least as urgent as `min_severity`, until the event stream ends."""
    async for event in events:
        if event.at_least(min_severity):
            await speaker.say(event.text)


def _decode_wav(data: bytes) -> tuple[np.ndarray, int]:
    try:
        with wave.open(io.BytesIO(_fix_stream_header(data)), "rb") as wav:
            rate, width = wav.getframerate(), wav.getsampwidth()
            frames = wav.readframes(wav.getnframes())
    except (wave.Error, EOFError) as exc:
        raise AudioError(f"espeak-ng wrote an unreadable WAV: {exc}") from exc
    if width != 2:
        raise AudioError(f"espeak-ng wrote {8 * width}-bit audio; expected 16-bit")
    return np.frombuffer(frames, dtype="<i2"), rate


def _fix_stream_header(data: bytes) -> bytes:
    """espeak-ng's --stdout WAV has placeholder sizes (it cannot seek); patch them to the real length."""
    if len(data) < 44 or data[:4] != b"RIFF" or data[36:40] != b"data":
        return data
    size = len(data) - 44
    return data[:4] + (size + 36).to_bytes(4, "little") + data[8:40] + size.to_bytes(4, "little") + data[44:]
