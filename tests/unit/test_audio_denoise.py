"""Noise removal of one utterance: stationary noise is reduced (mildly: see lookout/audio/denoise.py), the
speech stays."""

from __future__ import annotations

import numpy as np

from lookout.audio.denoise import spectral_subtract
from lookout.bench.speech_set import pink_noise


def _speech_like(n: int, rng: np.random.Generator) -> np.ndarray:
    """Voiced bursts: a 150 Hz pulse train with formant-like partials, on for 0.2 s, off for 0.1 s."""
    t = np.arange(n) / 16000
    voiced = sum(np.sin(2 * np.pi * f * t) / (1 + i) for i, f in enumerate((150, 450, 900, 1400, 2500)))
    gate = (t % 0.3) < 0.2
    return 3000 * voiced * gate * (1 + 0.1 * rng.standard_normal(n))


def test_pink_noise_over_a_whole_utterance_is_reduced_and_the_speech_kept() -> None:
    rng = np.random.default_rng(0)
    n = 16000 * 2
    speech = _speech_like(n, rng)
    noise = pink_noise(n, rng) * 600
    noisy = np.clip(speech + noise, -32768, 32767).astype(np.int16)
    cleaned = spectral_subtract(noisy).astype(np.float64)
    assert cleaned.shape == noisy.shape
    error_before = np.mean((noisy - speech) ** 2)
    error_after = np.mean((cleaned - speech) ** 2)
    assert error_after < 0.95 * error_before
    gaps = (np.arange(n) / 16000 % 0.3) > 0.22
    assert np.std(cleaned[gaps]) < 0.9 * np.std(noise[gaps])
    assert abs(np.std(cleaned[~gaps]) / np.std(speech[~gaps]) - 1) < 0.1


def test_short_input_is_returned_unchanged() -> None:
    short = np.arange(100, dtype=np.int16)
    assert spectral_subtract(short) is short
