"""PocketSphinx's keyphrase search (kws) over a speech-set stream, for `lookout bench speech --kws`.

Every phrase of the stream is spotted at a permissive threshold; a detection's score is the keyphrase
path's log-likelihood against PocketSphinx's free phone loop over the same frames (its own unit, the
decoder's scaled log base 1.0001), so any per-phrase threshold above the permissive one can be counted
afterwards from the saved scores. Measured against the grammar and check, and not kept (docs/benchmarks.md).
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lookout.audio.microphone import SAMPLE_RATE
from lookout.audio.recogniser import DECODER_OPTIONS
from lookout.bench.speech_set import Stream, load_samples

if TYPE_CHECKING:
    from lookout.bench.speech import Scored

PERMISSIVE = 1e-60
"""Keyphrase threshold of the decode: lower than any score worth counting."""
KWS_MAX = 1500
"""PocketSphinx subtracts this from a detection's score before it reports it."""
LATE_S = 0.8


def kws_scores(stream: Stream, options: dict[str, Any]) -> tuple[list[list[Scored]], float, float]:
    """Per clip, every phrase spotted in it with its score and decision latency; CPU and audio seconds
    (`options` are not used: the keyphrase search has none of the recogniser's)."""
    import pocketsphinx

    samples = load_samples(stream)
    settings: dict[str, Any] = {**DECODER_OPTIONS, "cmn": "live"}
    decoder: Any = pocketsphinx.Decoder(lm=None, logfn=os.devnull, samprate=SAMPLE_RATE, **settings)
    log_base = decoder.logmath.log_to_ln(1)
    with tempfile.TemporaryDirectory(prefix="lookout-kws-") as tmp:
        keyfile = Path(tmp) / "phrases.kws"
        keyfile.write_text("".join(f"{p} /{PERMISSIVE:g}/\n" for p in stream.phrases))
        decoder.add_kws("kws", str(keyfile))
    decoder.activate_search("kws")
    delay_s = decoder.config["kws_delay"] / 100
    cpu = time.process_time()
    decoder.start_utt()
    step = SAMPLE_RATE  # one second at a time; detections are read at the end
    for start in range(0, len(samples), step):
        decoder.process_raw(samples[start : start + step].tobytes())
    decoder.end_utt()
    found = [
        (seg.word.strip(), seg.end_frame / 100, math.log(seg.prob) / log_base + KWS_MAX)
        for seg in decoder.seg() or []
        if seg.prob > 0
    ]
    cpu = time.process_time() - cpu
    from lookout.bench.speech import Scored

    per_clip = []
    for clip in stream.clips:
        inside = [Scored(p, score, end + delay_s - clip.speech_end_s) for p, end, score in found
                  if clip.start_s < end <= clip.end_s + LATE_S]  # fmt: skip
        per_clip.append(inside)
    return per_clip, cpu, len(samples) / SAMPLE_RATE
