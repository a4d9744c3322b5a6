"""`lookout speech listen` and `lookout speech say`: try the recogniser and the speech feedback."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import resample_poly

from lookout.audio.microphone import SAMPLE_RATE, Microphone, SoundDeviceMicrophone, WavMicrophone
from lookout.audio.recogniser import PocketSphinxRecogniser, Recogniser, listen
from lookout.audio.speaker import EspeakSpeaker
from lookout.audio.synth import write_wav
from lookout.cli.config import settings_from_args
from lookout.runtime.clock import FakeClock, MonotonicClock


def _device(value: str | None) -> int | str | None:
    return int(value) if value is not None and value.isdigit() else value


def _recogniser(args: argparse.Namespace, settings: Any) -> Recogniser:
    secret = settings.audio.porcupine_access_key
    key = args.porcupine_key or (secret.get_secret_value() if secret else None)
    if key:
        from lookout.audio.porcupine import PorcupineRecogniser

        keywords = [Path(k) for k in args.keyword] or list(settings.audio.porcupine_keywords)
        return PorcupineRecogniser(key, keywords, args.phrase or None)
    return PocketSphinxRecogniser(args.phrase)


async def _listen(args: argparse.Namespace, settings: Any) -> int:
    recogniser = _recogniser(args, settings)
    microphone: Microphone
    if args.wav:
        clock: FakeClock | MonotonicClock = FakeClock() if not args.realtime else MonotonicClock()
        microphone = WavMicrophone(Path(args.wav), clock, realtime=args.realtime)
        start = clock.now()
    else:
        clock = MonotonicClock()
        microphone = SoundDeviceMicrophone(_device(args.device or settings.audio.input_device), clock)
        start = clock.now()
        print(f"listening for: {', '.join(recogniser.phrases)} (Ctrl-C stops)", flush=True)
    async for heard in listen(microphone, recogniser):
        print(f"{heard.t - start:8.2f}  {heard.phrase}" + (f"    [{heard.text}]" if args.verbose else ""))
    return 0


def _listen_cmd(args: argparse.Namespace) -> int:
    if not args.phrase and not args.keyword:
        raise SystemExit("lookout speech listen: give at least one --phrase")
    return asyncio.run(_listen(args, settings_from_args(args)))


async def _say(args: argparse.Namespace, settings: Any) -> int:
    speaker = EspeakSpeaker(
        args.voice or settings.audio.voice,
        args.wpm or settings.audio.words_per_minute,
        _device(settings.audio.output_device),
    )
    text = " ".join(args.text)
    if args.wav_out:
        samples, rate = await speaker.render(text)
        if rate != SAMPLE_RATE:  # written at the microphone rate so `speech listen --wav` takes it
            resampled = resample_poly(samples.astype(np.float64), SAMPLE_RATE, rate)
            samples, rate = np.clip(resampled, -32768, 32767).astype(np.int16), SAMPLE_RATE
        write_wav(Path(args.wav_out), samples)
        print(f"wrote {args.wav_out} ({len(samples) / rate:.2f} s at {rate} Hz)")
    else:
        await speaker.say(text)
    return 0


def _say_cmd(args: argparse.Namespace) -> int:
    return asyncio.run(_say(args, settings_from_args(args)))


def register(subparsers: Any) -> None:
    """Add the `speech` command group."""
    parser = subparsers.add_parser("speech", help="speech commands and feedback")
    sub = parser.add_subparsers(dest="speech_command", metavar="SUBCOMMAND", required=True)

    listen_p = sub.add_parser("listen", help="print the command phrases heard, with their times in seconds")
    listen_p.add_argument("--wav", help="16 kHz mono 16-bit WAV file instead of the microphone")
    listen_p.add_argument("--phrase", action="append", default=[], help="a command phrase (repeatable)")
    listen_p.add_argument("--realtime", action="store_true", help="replay the WAV file at its own pace")
    listen_p.add_argument("--device", help="input device index or name (default: settings, then system)")
    listen_p.add_argument("--porcupine-key", help="Picovoice AccessKey: Porcupine instead of PocketSphinx")
    listen_p.add_argument("--keyword", action="append", default=[], help="Porcupine .ppn file (repeatable)")
    listen_p.set_defaults(func=_listen_cmd)

    say_p = sub.add_parser("say", help="say a text with espeak-ng (logged when there is no sound card)")
    say_p.add_argument("text", nargs="+")
    say_p.add_argument("--voice", help="espeak-ng voice (default: settings)")
    say_p.add_argument("--wpm", type=int, help="words per minute (default: settings)")
    say_p.add_argument("--wav-out", help="write the speech to this 16 kHz WAV file instead of playing it")
    say_p.set_defaults(func=_say_cmd)
