"""`lookout bench speech`: command recognition over espeak-ng voices: hits, false alarms, speed, latency."""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from rich.table import Table

from lookout.audio.microphone import BLOCK_SAMPLES, SAMPLE_RATE, AudioBlock
from lookout.audio.recogniser import DEFAULT_FILLERS, PocketSphinxRecogniser
from lookout.audio.synth import synthesise_stream
from lookout.bench import table_console

COMMANDS = ("lookout go", "lookout next", "cut to blue", "lookout stop", "lookout main", "lookout again")
NEAR_MISSES = (
    "look at me", "cut the glue", "the weather is nice today", "cut it out",
    "go next to the blue car", "look out for the bus",
)  # fmt: skip
WARM_UP = "testing the microphone"


def run_stream(texts: list[str], voice: str, wpm: int, fillers: tuple[str, ...]) -> dict[str, Any]:
    """Decode one stream (warm-up, then `texts`); per text, the phrases heard after it began."""
    samples, ends = synthesise_stream([WARM_UP, *texts], voice, wpm)
    recogniser = PocketSphinxRecogniser(COMMANDS, fillers=fillers)
    heard: list[tuple[float, str, float]] = []
    cpu = time.process_time()
    for start in range(0, len(samples), BLOCK_SAMPLES):
        block = AudioBlock(start / SAMPLE_RATE, samples[start : start + BLOCK_SAMPLES])
        heard += [(h.t, h.phrase, block.t_end - h.t) for h in recogniser.feed(block)]
    heard += [(h.t, h.phrase, 0.0) for h in recogniser.finish()]
    cpu = time.process_time() - cpu
    starts = [0.0, *ends[:-1]]
    per_text = [[p for t, p, _ in heard if starts[i + 1] < t <= ends[i + 1] + 0.6] for i in range(len(texts))]
    latency = [lat for _, _, lat in heard]
    return {"per_text": per_text, "cpu_s": cpu, "audio_s": len(samples) / SAMPLE_RATE, "latency": latency}


def _bench(args: argparse.Namespace) -> int:
    fillers = tuple(args.fillers.split(",")) if args.fillers else DEFAULT_FILLERS
    rows: list[dict[str, Any]] = []
    for voice in args.voices.split(","):
        for wpm in (int(w) for w in args.wpm.split(",")):
            cmd = run_stream(list(COMMANDS), voice, wpm, fillers)
            miss = run_stream(list(NEAR_MISSES), voice, wpm, fillers)
            hits = sum(heard == [c] for heard, c in zip(cmd["per_text"], COMMANDS, strict=True))
            alarms = [t for heard, t in zip(miss["per_text"], NEAR_MISSES, strict=True) if heard]
            latency = cmd["latency"] + miss["latency"]
            rows.append(
                {
                    "voice": voice,
                    "wpm": wpm,
                    "commands_heard": hits,
                    "commands": len(COMMANDS),
                    "false_alarms": len(alarms),
                    "near_misses": len(NEAR_MISSES),
                    "false_alarm_texts": alarms,
                    "real_time_factor": (cmd["cpu_s"] + miss["cpu_s"]) / (cmd["audio_s"] + miss["audio_s"]),
                    "decision_latency_s": sum(latency) / len(latency) if latency else None,
                }
            )
    if args.json:
        print(json.dumps({"fillers": list(fillers), "rows": rows}))
        return 0
    table = Table(title=f"speech commands, fillers: {' '.join(fillers)}")
    for column in ("voice", "wpm", "commands", "false alarms", "CPU x real time", "latency s", "alarms on"):
        table.add_column(column)
    for r in rows:
        latency = "-" if r["decision_latency_s"] is None else f"{r['decision_latency_s']:.2f}"
        table.add_row(
            r["voice"],
            str(r["wpm"]),
            f"{r['commands_heard']}/{r['commands']}",
            f"{r['false_alarms']}/{r['near_misses']}",
            f"{r['real_time_factor']:.3f}",
            latency,
            "; ".join(r["false_alarm_texts"]),
        )
    table_console().print(table)
    return 0


def register(subparsers: Any) -> None:
    """Add `lookout bench speech`."""
    parser = subparsers.add_parser("speech", help="speech command recognition over espeak-ng voices")
    parser.add_argument(
        "--voices", default="en-us,en-gb-x-rp,en-us+f3", help="espeak-ng voices, comma-separated"
    )
    parser.add_argument("--wpm", default="130,160", help="speaking rates, comma-separated")
    parser.add_argument(
        "--fillers", default="", help="filler words, comma-separated (default: the built-in set)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_bench)
