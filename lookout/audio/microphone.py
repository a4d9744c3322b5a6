"""Microphones: 16 kHz mono int16 blocks from a sound device, a replayed WAV file, or a fake."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import wave
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from lookout.errors import AudioError, DataError
from lookout.runtime.clock import Clock, MonotonicClock
from lookout.runtime.queues import LatestChannel

log = logging.getLogger(__name__)

SAMPLE_RATE = 16000
"""Every microphone delivers this rate, which the recognisers expect."""
BLOCK_SAMPLES = 480
"""30 ms blocks: the frame length of the speech endpointer."""

Samples = npt.NDArray[np.int16]


@dataclass(frozen=True, slots=True)
class AudioBlock:
    """Consecutive mono int16 samples whose first one was captured at clock time `t` (s)."""

    t: float
    samples: Samples
    sample_rate: int = SAMPLE_RATE

    @property
    def t_end(self) -> float:
        """Clock time just after the last sample."""
        return self.t + len(self.samples) / self.sample_rate


class Microphone(Protocol):
    """A source of audio blocks; iterating `blocks()` opens the device and leaving it closes it."""

    def blocks(self) -> AsyncIterator[AudioBlock]:
        """Every block from now on, until the source ends or the iteration is left."""
        ...


def import_sounddevice() -> ModuleType:
    """The sounddevice module; AudioError when it or the PortAudio library is missing."""
    try:
        import sounddevice
    except OSError as exc:  # sounddevice raises OSError when libportaudio is absent
        raise AudioError(
            f"audio unavailable: {exc} (install the Debian package libportaudio2, or use a WAV file)"
        ) from exc
    except ImportError as exc:
        raise AudioError(f"audio unavailable: the sounddevice package is not installed ({exc})") from exc
    module: ModuleType = sounddevice
    return module


class SoundDeviceMicrophone:
    """The real microphone through PortAudio; blocks the reader is too slow for are dropped and counted."""

    def __init__(
        self,
        device: int | str | None = None,
        clock: Clock | None = None,
        block_samples: int = BLOCK_SAMPLES,
        queue_blocks: int = 200,
    ) -> None:
        self.device = device
        self._clock = clock or MonotonicClock()
        self._block_samples = block_samples
        self._queue_blocks = queue_blocks
        self.dropped = 0

    async def blocks(self) -> AsyncIterator[AudioBlock]:
        """Capture until the iteration is left; AudioError when no input device can be opened."""
        sd = import_sounddevice()
        loop = asyncio.get_running_loop()
        channel: LatestChannel[AudioBlock] = LatestChannel(self._queue_blocks)
        clock = self._clock

        def on_audio(indata: Any, frames: int, time_info: Any, status: Any) -> None:
            samples = np.frombuffer(bytes(indata), dtype=np.int16).copy()
            block = AudioBlock(clock.now() - frames / SAMPLE_RATE, samples)
            with contextlib.suppress(RuntimeError):  # the loop has closed under a late callback
                loop.call_soon_threadsafe(channel.put, block)

        stream = self._open(sd, on_audio)
        try:
            async for block in channel:
                yield block
        finally:
            self.dropped = channel.dropped
            stream.stop()
            stream.close()

    def _open(self, sd: ModuleType, callback: Any) -> Any:
        name = "the default input device" if self.device is None else f"input device {self.device!r}"
        try:
            stream = sd.RawInputStream(
                samplerate=SAMPLE_RATE,
                blocksize=self._block_samples,
                device=self.device,
                channels=1,
                dtype="int16",
                callback=callback,
            )
            stream.start()
        except Exception as exc:  # PortAudioError, or ValueError for an unknown device name
            raise AudioError(f"cannot open {name}: {exc} ({_input_devices(sd)})") from exc
        return stream


class WavMicrophone:
    """Replays a 16 kHz mono 16-bit WAV file as microphone blocks, paced on the clock when `realtime`,
    over and over when `loop`."""

    def __init__(
        self,
        path: Path,
        clock: Clock | None = None,
        block_samples: int = BLOCK_SAMPLES,
        realtime: bool = False,
        loop: bool = False,
    ) -> None:
        self.path = Path(path)
        self._clock = clock or MonotonicClock()
        self._block_samples = block_samples
        self._realtime = realtime
        self._loop = loop
        self.samples = read_wav(self.path)
        self.plays = 0

    async def blocks(self) -> AsyncIterator[AudioBlock]:
        """The file's blocks; the first sample is at the clock time the iteration starts."""
        t0 = self._clock.now()
        while True:
            for block in _chunks(self.samples, self._block_samples, t0):
                if self._realtime:
                    await self._clock.sleep(block.t_end - self._clock.now())
                else:
                    await asyncio.sleep(0)
                yield block
            self.plays += 1
            if not self._loop or not len(self.samples):
                return
            t0 += len(self.samples) / SAMPLE_RATE


class FakeMicrophone:
    """Yields given samples as blocks starting at `t0`, then raises `error` if one is given."""

    def __init__(
        self,
        samples: Samples,
        t0: float = 0.0,
        block_samples: int = BLOCK_SAMPLES,
        error: Exception | None = None,
    ) -> None:
        self.samples = samples
        self._t0 = t0
        self._block_samples = block_samples
        self._error = error

    async def blocks(self) -> AsyncIterator[AudioBlock]:
        """The samples in blocks, then the error."""
        for block in _chunks(self.samples, self._block_samples, self._t0):
            await asyncio.sleep(0)
            yield block
        if self._error is not None:
            raise self._error


def read_wav(path: Path) -> Samples:
    """The samples of a 16 kHz mono 16-bit WAV file; DataError naming the file otherwise."""
    try:
        with wave.open(str(path), "rb") as wav:
            rate, channels, width = wav.getframerate(), wav.getnchannels(), wav.getsampwidth()
            data = wav.readframes(wav.getnframes())
    except FileNotFoundError as exc:
        raise DataError(f"{path}: no such WAV file") from exc
    except (wave.Error, EOFError, OSError) as exc:
        raise DataError(f"{path}: not a readable WAV file ({exc})") from exc
    if (rate, channels, width) != (SAMPLE_RATE, 1, 2):
        raise DataError(
            f"{path}: {rate} Hz, {channels} channel(s), {8 * width}-bit; LookOut needs 16000 Hz mono 16-bit "
            f"(convert with: sox IN.wav -r 16000 -c 1 -b 16 OUT.wav)"
        )
    return np.frombuffer(data, dtype="<i2").astype(np.int16)


def _chunks(samples: Samples, block_samples: int, t0: float) -> Iterator[AudioBlock]:
    for start in range(0, len(samples), block_samples):
        yield AudioBlock(t0 + start / SAMPLE_RATE, samples[start : start + block_samples])


def _input_devices(sd: ModuleType) -> str:
    try:
        devices = [d for d in sd.query_devices() if d.get("max_input_channels", 0) > 0]
    except Exception as exc:
        return f"listing devices failed: {exc}"
    if not devices:
        return "no audio input device is present"
    return "input devices: " + ", ".join(f"{d['index']}: {d['name']}" for d in devices)
