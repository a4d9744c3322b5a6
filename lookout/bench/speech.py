"""`lookout bench speech`: commands heard, near-misses and everyday talk taken for commands, latency.

Runs the recogniser over the generated set (lookout/bench/speech_set.py) once with every hypothesis
scored, then counts at the chosen threshold; `--sweep` lists other thresholds on the tuning part.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import statistics
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rich.table import Table

from lookout.audio.microphone import BLOCK_SAMPLES, SAMPLE_RATE, AudioBlock
from lookout.audio.recogniser import (
    DEFAULT_PHONE_THRESHOLD,
    DEFAULT_THRESHOLD,
    ENDPOINT_WINDOW_S,
    Heard,
    PocketSphinxRecogniser,
    Thresholds,
)
from lookout.bench import table_console
from lookout.bench.speech_set import VOICES, Clip, Stream, build_set, load_samples, piper_python, setup_piper
from lookout.settings import load_settings

LATE_S = 0.8
"""A phrase decided this long after a clip's audio ends still belongs to it."""


@dataclass(frozen=True, slots=True)
class Scored:
    """A phrase the grammar heard in a clip, with its confidence and decision latency (s)."""

    phrase: str
    confidence: float
    latency_s: float
    weakest_phone: float = math.inf
    phones: tuple[tuple[str, int, int], ...] = ()


def decode_stream(stream: Stream, options: dict[str, Any]) -> tuple[list[list[Scored]], float, float]:
    """Per clip, the scored phrases; and the CPU time and audio length (s) of the stream (`options`: the
    recogniser's keyword arguments)."""
    samples = load_samples(stream)
    everything = Thresholds(-math.inf, phone=-math.inf)
    recogniser = PocketSphinxRecogniser(stream.phrases, thresholds=everything, **options)
    found: list[tuple[float, Heard, float]] = []  # (t, heard, decided at)
    cpu = time.process_time()
    for start in range(0, len(samples), BLOCK_SAMPLES):
        block = AudioBlock(start / SAMPLE_RATE, samples[start : start + BLOCK_SAMPLES])
        busy = time.thread_time()  # CPU time: the machine is shared, wall time would count the others
        heard = recogniser.feed(block)
        spent = time.thread_time() - busy
        found += [(h.t, h, block.t_end + spent) for h in heard]
    found += [(h.t, h, h.t) for h in recogniser.finish()]
    cpu = time.process_time() - cpu
    per_clip: list[list[Scored]] = []
    for clip in stream.clips:
        inside = [f for f in found if clip.start_s < f[0] <= clip.end_s + LATE_S]
        per_clip.append(
            [Scored(h.phrase, h.confidence, at - clip.speech_end_s, h.weakest_phone, h.phones)
             for _, h, at in inside]
        )  # fmt: skip
    return per_clip, cpu, len(samples) / SAMPLE_RATE


@dataclass(frozen=True, slots=True)
class Row:
    """One clip of the set as decoded: its voice and voice group, and the phrases scored in it."""

    voice: str
    group: str
    clip: Clip
    scored: list[Scored]


def count(rows: Sequence[Row], threshold: float, phone: float = -math.inf) -> dict[str, Any]:
    """Commands heard, near-misses and everyday sentences taken for a command, at `threshold` and the
    phone threshold `phone`."""
    out: dict[str, Any] = {}
    accepting = Thresholds(threshold, phone=phone)
    for kind in ("command", "near_miss", "everyday"):
        mine = [r for r in rows if r.clip.kind == kind]
        out[kind] = [sum(_taken(r.clip, r.scored, accepting) for r in mine), len(mine)]
    return out


def decode_set(
    streams: Sequence[Stream], options: dict[str, Any], jobs: int, kws: bool = False
) -> tuple[list[Row], float, float]:
    """Every clip of `streams` decoded (`jobs` streams at once), by the recogniser or (`kws`) PocketSphinx's
    keyphrase search; and the CPU time and audio length (s)."""
    from lookout.bench.speech_kws import kws_scores

    rows: list[Row] = []
    cpu = audio = 0.0
    with ProcessPoolExecutor(jobs) as pool:
        decoded = pool.map(kws_scores if kws else decode_stream, streams, [options] * len(streams))
        for stream, (per_clip, c, a) in zip(streams, decoded, strict=True):
            cpu, audio = cpu + c, audio + a
            v = stream.voice
            rows += [Row(v.name, v.group, clip, s) for clip, s in zip(stream.clips, per_clip, strict=True)]
    return rows, cpu, audio


def save_rows(path: Path, rows: Sequence[Row], cpu: float, audio: float) -> None:
    """Every decoded clip, to re-count later at other thresholds (`--from-raw`)."""
    clips = [{"voice": r.voice, "group": r.group, **asdict(r.clip), "scored": [asdict(x) for x in r.scored]}
             for r in rows]  # fmt: skip
    path.write_text(json.dumps({"cpu_s": cpu, "audio_s": audio, "clips": clips}))


def load_rows(path: Path) -> tuple[list[Row], float, float]:
    """Rows saved by `save_rows` (or a bare list of clips: CPU time unknown)."""
    data = json.loads(path.read_text())
    clips, cpu, audio = (
        (data, 0.0, 1.0) if isinstance(data, list) else (data["clips"], data["cpu_s"], data["audio_s"])
    )
    fields = set(Clip.__dataclass_fields__)
    rows = [Row(c["voice"], c["group"], Clip(**{k: v for k, v in c.items() if k in fields}),
                [_scored(x) for x in c["scored"]]) for c in clips]  # fmt: skip
    return rows, cpu, audio


def _scored(saved: dict[str, Any]) -> Scored:
    phones = tuple((str(n), int(f), int(s)) for n, f, s in saved.get("phones", ()))
    return Scored(**{**saved, "phones": phones})


def _taken(clip: Clip, scored: list[Scored], thresholds: Thresholds) -> bool:
    """A command clip heard as itself, or another clip taken for any command, at `thresholds`."""
    return any(thresholds.accepts(x) and (clip.kind != "command" or x.phrase == clip.phrase) for x in scored)


def _pct(pair: list[int]) -> str:
    return f"{pair[0]}/{pair[1]} ({100 * pair[0] / max(pair[1], 1):.1f} %)"


async def feedback_latency(texts: Sequence[str]) -> list[float]:
    """Seconds from an event to its speech being ready to play (espeak-ng rendering), per text."""
    from lookout.audio.speaker import EspeakSpeaker

    speaker = EspeakSpeaker()
    out = []
    for text in texts:
        t0 = time.perf_counter()
        await speaker.render(text)
        out.append(time.perf_counter() - t0)
    return out


def _bench(args: argparse.Namespace) -> int:
    settings = load_settings()
    python = piper_python()
    if args.setup_piper:
        setup_piper(python)
    if args.from_raw:
        rows, cpu, audio = load_rows(Path(args.from_raw))
    else:
        wanted = [n.strip() for n in args.voices.split(",") if n.strip()]
        voices = [
            v for v in VOICES if not wanted or any(v.name == n or v.name.startswith(n + " ") for n in wanted)
        ]
        streams = build_set(settings.cache, voices, python)
        if args.tuning_only:
            streams = [s for s in streams if any(c.tune for c in s.clips)]
        options = {"verify": not args.no_verify, "endpoint_window_s": args.endpoint_window}
        rows, cpu, audio = decode_set(streams, options, args.jobs, args.kws)
    if args.raw:
        save_rows(Path(args.raw), rows, cpu, audio)
    threshold, phone = args.threshold, args.phone_threshold
    accepting = Thresholds(threshold, phone=phone)
    report: dict[str, Any] = {
        "threshold": threshold,
        "phone_threshold": phone,
        "verify": not args.no_verify,
        "kws": args.kws,
        "endpoint_window_s": args.endpoint_window,
        "cpu_per_audio": cpu / audio,
    }
    parts = {"tuning": [r for r in rows if r.clip.tune], "held-out": [r for r in rows if not r.clip.tune]}
    for part, mine in [("all", rows), *parts.items()]:
        for group in ("natural", "espeak"):
            report[f"{part}/{group}"] = count([r for r in mine if r.group == group], threshold, phone)
        report[f"{part}/everyday-all"] = count(mine, threshold, phone)["everyday"]
    latencies = [
        x.latency_s
        for r in rows
        if r.clip.kind == "command"
        for x in r.scored
        if x.phrase == r.clip.phrase and accepting.accepts(x)
    ]
    if latencies:
        ordered = sorted(latencies)
        report["decision_latency_s"] = {"median": statistics.median(ordered),
                                        "p90": ordered[int(0.9 * (len(ordered) - 1))]}  # fmt: skip
    feedback = asyncio.run(feedback_latency(["heard lookout go", "Automatic. storyboard, step 1 of 4."] * 3))
    report["feedback_latency_s"] = {"median": statistics.median(feedback), "max": max(feedback)}
    if args.sweep:
        sweep = {}
        for t in args.sweep:
            tuned = parts["tuning"]
            sweep[str(t)] = {
                g: count([r for r in tuned if r.group == g], t, phone) for g in ("espeak", "natural")
            }
        report["sweep_tuning"] = sweep
    if args.misses:
        report["errors"] = [
            {"voice": r.voice, "kind": r.clip.kind, "text": r.clip.text, "noisy": r.clip.noisy,
             "heard": [(x.phrase, round(x.confidence, 2), round(x.weakest_phone, 1)) for x in r.scored]}
            for r in rows
            if (r.clip.kind == "command") != _taken(r.clip, r.scored, accepting)
        ]  # fmt: skip
    if args.json:
        print(json.dumps(report))
        return 0
    _print(report)
    return 0


def _print(report: dict[str, Any]) -> None:
    table = Table(title=f"speech commands at confidence >= {report['threshold']:g}")
    for column in ("part", "voices", "commands heard", "near-misses taken", "everyday taken"):
        table.add_column(column)
    for part in ("tuning", "held-out", "all"):
        for group in ("natural", "espeak"):
            r = report[f"{part}/{group}"]
            table.add_row(part, group, _pct(r["command"]), _pct(r["near_miss"]), _pct(r["everyday"]))
    console = table_console()
    console.print(table)
    console.print(
        f"everyday, all voices: {_pct(report['all/everyday-all'])}; CPU/audio {report['cpu_per_audio']:.3f}"
    )
    if "decision_latency_s" in report:
        d = report["decision_latency_s"]
        console.print(
            f"command decided after end of speech: median {d['median']:.3f} s, p90 {d['p90']:.3f} s"
        )
    f = report["feedback_latency_s"]
    console.print(f"spoken feedback ready after the event: median {f['median']:.3f} s, max {f['max']:.3f} s")


def register(subparsers: Any) -> None:
    """Add `lookout bench speech`."""
    parser = subparsers.add_parser(
        "speech", help="speech commands: heard, near-misses, everyday talk, latency"
    )
    parser.add_argument(
        "--voices",
        default="",
        help="only these voices, comma-separated: a name (`piper joe x1`) or its start (`espeak en-us`)",
    )
    parser.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD, help="confidence threshold")
    parser.add_argument(
        "--phone-threshold",
        type=float,
        default=DEFAULT_PHONE_THRESHOLD,
        help="per-frame acoustic score every phone of a phrase needs",
    )
    parser.add_argument(
        "--sweep", type=float, nargs="*", help="also count these thresholds on the tuning part"
    )
    parser.add_argument(
        "--kws", action="store_true", help="PocketSphinx's keyphrase search instead (scores in its units)"
    )
    parser.add_argument("--no-verify", action="store_true", help="the grammar alone (no confidence check)")
    parser.add_argument(
        "--endpoint-window", type=float, default=ENDPOINT_WINDOW_S, help="the endpointer's window (s)"
    )
    parser.add_argument("--setup-piper", action="store_true", help="first make the Piper voice environment")
    parser.add_argument("--misses", action="store_true", help="list every error (with --json)")
    parser.add_argument(
        "--tuning-only", action="store_true", help="decode only the streams of the tuning part"
    )
    parser.add_argument("--jobs", type=int, default=1, help="decode this many streams at once")
    parser.add_argument("--from-raw", metavar="FILE", help="count a --raw file again instead of decoding")
    parser.add_argument("--raw", metavar="OUT", help="write every clip's scored phrases to this JSON file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_bench)
