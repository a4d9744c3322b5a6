"""Leniency: the paper's radius mapping, h(d), and the augmented-point Kalman filter."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from lookout.control.leniency import (
    LeniencyFilter,
    leniency_curves,
    leniency_gain,
    params_from_radius,
    process_variance,
)
from lookout.errors import ConfigError

ETA = (0.05, 0.01)


@pytest.mark.parametrize("r", [0.02, 0.05, 0.2, 0.45])
def test_params_follow_the_paper(r: float) -> None:
    p = params_from_radius(r)
    assert p.a == pytest.approx(1.2 * r - 0.005)
    assert p.v == pytest.approx(42.0 * (r - 0.5) ** 8)
    assert p.q == pytest.approx(20.0 / (r + 0.01))


@pytest.mark.parametrize("r", [0.0, -0.1])
def test_non_positive_radius_is_rejected(r: float) -> None:
    with pytest.raises(ConfigError, match="radius"):
        params_from_radius(r)


@pytest.mark.parametrize("r", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("eta", ETA)
def test_h_at_zero_error_is_eta_times_clamped_lift(r: float, eta: float) -> None:
    p = params_from_radius(r)
    expected = eta * min(1.0, max(0.0, math.exp(-p.q * p.a) + p.v))
    assert process_variance(0.0, p, eta) == pytest.approx(expected)


def test_h_reaches_the_cap_at_the_agnostic_gap_and_stays() -> None:
    p = params_from_radius(0.1)
    assert process_variance(p.a, p, 0.05) == pytest.approx(0.05)
    assert process_variance(5.0, p, 0.05) == pytest.approx(0.05)


def test_gain_is_monotone_and_clamped() -> None:
    for r in (0.03, 0.1, 0.3, 0.9):
        p = params_from_radius(r)
        values = [leniency_gain(d, p) for d in np.linspace(0.0, 1.0, 400)]
        assert all(0.0 <= v <= 1.0 for v in values)
        assert all(b >= a for a, b in itertools.pairwise(values))


def test_large_radius_lifts_less_and_ramps_later() -> None:
    small, large = params_from_radius(0.05), params_from_radius(0.3)
    assert leniency_gain(0.0, small) > leniency_gain(0.0, large)
    assert leniency_gain(0.1, small) == 1.0
    assert leniency_gain(0.1, large) < 0.01


def test_curves_for_plotting() -> None:
    curves = leniency_curves((0.05, 0.2), d_max=0.4, samples=41)
    assert curves.gain.shape == (2, 41)
    assert curves.d[0] == 0.0
    assert curves.d[-1] == pytest.approx(0.4)
    assert curves.gain[0, 0] == pytest.approx(leniency_gain(0.0, params_from_radius(0.05)))
    assert curves.gain[1, -1] == 1.0


def _run(filt: LeniencyFilter, points: list[tuple[float, float]], dt: float) -> list[tuple[float, float]]:
    return [filt.update(p, dt) for p in points]


def test_jitter_inside_the_ellipse_barely_moves_the_augmented_point() -> None:
    rng = np.random.default_rng(3)
    filt = LeniencyFilter((0.5, 0.5), (0.2, 0.2), ETA)
    noisy = [(0.5 + rng.normal(0, 0.03), 0.5 + rng.normal(0, 0.03)) for _ in range(90)]
    out = np.array(_run(filt, noisy, 1 / 30))
    assert np.abs(out - 0.5).max() < 0.01
    assert np.std(out[:, 0]) < 0.1 * np.std(np.array(noisy)[:, 0])


def test_leaving_the_ellipse_makes_the_augmented_point_follow() -> None:
    filt = LeniencyFilter((0.5, 0.5), (0.05, 0.05), ETA)
    out = _run(filt, [(0.8, 0.5)] * 60, 1 / 30)  # 2 s well outside a = 0.055
    assert out[-1][0] == pytest.approx(0.8, abs=0.01)
    assert filt.h[0] > 0.0


def test_larger_radius_is_lazier() -> None:
    offsets = [(0.56, 0.5)] * 30
    tight = _run(LeniencyFilter((0.5, 0.5), (0.05, 0.05), ETA), offsets, 1 / 30)[-1][0]
    loose = _run(LeniencyFilter((0.5, 0.5), (0.2, 0.2), ETA), offsets, 1 / 30)[-1][0]
    assert tight - 0.5 > 3.0 * (loose - 0.5)


def test_vertical_cap_makes_vertical_lazier() -> None:
    filt = LeniencyFilter((0.5, 0.5), (0.05, 0.05), ETA)
    out = _run(filt, [(0.7, 0.7)] * 10, 1 / 30)[-1]
    assert out[0] - 0.5 > out[1] - 0.5 > 0.0


def test_response_time_is_similar_at_10_and_30_hz() -> None:
    at10 = _run(LeniencyFilter((0.5, 0.5), (0.05, 0.05), ETA), [(0.7, 0.5)] * 10, 0.1)[-1][0]
    at30 = _run(LeniencyFilter((0.5, 0.5), (0.05, 0.05), ETA), [(0.7, 0.5)] * 30, 1 / 30)[-1][0]
    assert at10 == pytest.approx(at30, abs=0.02)


def test_degenerate_radii_are_used_as_the_minimum() -> None:
    filt = LeniencyFilter((0.5, 0.5), (0.0, float("nan")), ETA)
    assert filt.update((0.6, 0.6), 0.1) == filt.point
    assert all(math.isfinite(v) for v in filt.point)


def test_reset_jumps_to_the_new_point() -> None:
    filt = LeniencyFilter((0.5, 0.5), (0.1, 0.1), ETA)
    filt.reset((0.2, 0.9))
    assert filt.point == (0.2, 0.9)
