"""Noise removal for one utterance before it is decoded: spectral subtraction with the noise taken from the
utterance's own quietest frames.

PocketSphinx's own noise removal tracks the noise floor across the stream and misses noise that starts
with the speech (a generator, traffic, wind on the microphone); with 15 dB pink noise over a phrase it
heard about half the phrases of the speech set. Estimating the noise from the utterance itself (a low
percentile of each frequency bin's power) reduces such noise too (docs/benchmarks.md, "Speech").

The subtraction is mild: the 10th percentile of a noise bin's power is about a tenth of its mean, so
about 15 % of the mean noise power is taken off, and bins near the noise floor are cut most. These are the
first settings tried (on the tuning streams and one Piper stream); they were not tuned further.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import istft, stft

from lookout.audio.microphone import SAMPLE_RATE, Samples

FRAME = 400  # 25 ms
HOP = 100  # 6.25 ms
NOISE_PERCENTILE = 10.0
"""The noise of a frequency bin is its power in the quietest 10 % of the utterance's frames."""
OVER_SUBTRACT = 1.5
GAIN_FLOOR = 0.05
MIN_SAMPLES = 4 * FRAME


def spectral_subtract(samples: Samples) -> Samples:
    """`samples` (int16) with the utterance's stationary noise subtracted; short input is returned as is."""
    if len(samples) < MIN_SAMPLES:
        return samples
    _, _, spectrum = stft(samples.astype(np.float64), fs=SAMPLE_RATE, nperseg=FRAME, noverlap=FRAME - HOP)
    power = np.abs(spectrum) ** 2
    noise = np.percentile(power, NOISE_PERCENTILE, axis=1, keepdims=True)
    gain = np.maximum(1.0 - OVER_SUBTRACT * noise / np.maximum(power, 1e-9), GAIN_FLOOR)
    _, cleaned = istft(spectrum * np.sqrt(gain), fs=SAMPLE_RATE, nperseg=FRAME, noverlap=FRAME - HOP)
    out = np.zeros(len(samples))
    out[: min(len(cleaned), len(samples))] = cleaned[: len(samples)]
    return np.clip(np.rint(out), -32768, 32767).astype(np.int16)
