"""Closed loop on the synthetic harness: the full controller is far smoother than standard, and frames."""

from __future__ import annotations

import numpy as np
import pytest

from tests.unit.control_harness import run_loop

AT = (0.5, 0.45)


@pytest.mark.parametrize("fps", [10.0, 30.0])
@pytest.mark.parametrize("seed", [7, 2])
def test_full_control_is_smooth_and_keeps_the_actor_framed(fps: float, seed: int) -> None:
    full = run_loop("none", seed=seed, fps=fps)
    standard = run_loop("standard", seed=seed, fps=fps)
    assert full.in_frame_ratio >= 0.98
    assert full.jerk_rms <= 0.2 * standard.jerk_rms
    # Leniency lets a walking actor lead by up to about its radius: bounded, not free. The bound was 1.5x
    # while the controller fed the actor's own motion forward; that feed-forward is off by default now
    # (on real tracks it turns tracker jumps into jerk, docs/benchmarks.md) and the framing speed is
    # low-passed over 0.5 s, so this ideal-camera harness sees up to 1.8x (jerk 0.02x, not 0.07x).
    assert full.framing_error_p95(AT) <= 2.0 * standard.framing_error_p95(AT)


def test_smaller_leniency_frames_tighter() -> None:
    standard = run_loop("standard", fps=10.0)
    tight = run_loop("none", fps=10.0, leniency=(0.03, 0.03))
    loose = run_loop("none", fps=10.0, leniency=(0.08, 0.08))
    assert tight.framing_error_p95(AT) < loose.framing_error_p95(AT)
    assert tight.framing_error_p95(AT) <= 2.0 * standard.framing_error_p95(AT)
    assert tight.jerk_rms <= 0.2 * standard.jerk_rms


def test_ramped_weights_are_smoother_than_binary_through_a_dropout() -> None:
    ramped = run_loop("none", fps=10.0, dropout=(12.0, 14.5))
    binary = run_loop("binary-weights", fps=10.0, dropout=(12.0, 14.5))
    window = slice(110, 160)  # the dropout and the re-acquisition
    jerk = [np.abs(np.diff(r.angles[window], n=3, axis=0)).max() / r.dt**3 for r in (ramped, binary)]
    assert jerk[0] < 0.7 * jerk[1]


def test_actor_is_reacquired_after_a_long_dropout() -> None:
    result = run_loop("none", fps=10.0, dropout=(9.0, 12.5))
    assert result.in_frame_ratio >= 0.98
    after = result.screen[140:]
    assert np.abs(after[:, 0] - AT[0]).max() < 0.15


def test_harness_is_deterministic() -> None:
    a, b = run_loop("none", seed=3), run_loop("none", seed=3)
    assert np.array_equal(a.angles, b.angles)
    assert not np.array_equal(a.angles, run_loop("none", seed=4).angles)


def test_a_runner_who_turns_back_through_a_dropout_stays_in_frame() -> None:
    def runner(t: float) -> tuple[float, float]:
        return (15.0 * t if t < 8.0 else 120.0 - 15.0 * (t - 8.0)), 2.0 * np.sin(0.5 * t)

    full = run_loop("none", fps=10.0, walk=runner, duration_s=16.0, dropout=(5.0, 6.0))
    standard = run_loop("standard", fps=10.0, walk=runner, duration_s=16.0, dropout=(5.0, 6.0))
    assert full.in_frame_ratio == 1.0
    assert full.jerk_rms <= 0.3 * standard.jerk_rms  # the instant reversal itself needs a hard turn


@pytest.mark.parametrize("fps", [10.0, 30.0])
def test_the_target_filter_turns_to_a_moved_actor_without_swinging_far_past_it(fps: float) -> None:
    """framing_filter "target" smooths outside the camera's loop: the 0.5 s low-pass on the speed inside
    it ("speed") swings the camera about 49 % past an actor who steps 10 deg aside; the target's own
    critically damped filter alone would allow 13.5 %."""

    def step(t: float) -> tuple[float, float]:
        return (0.0 if t < 1.0 else 10.0), 0.0

    def turn(framing_filter: str) -> np.ndarray:
        config = {"framing_filter": framing_filter}
        result = run_loop(
            "none", fps=fps, walk=step, duration_s=8.0, dropout=(99.0, 99.0), noise=0.0, config=config
        )
        return result.angles[:, 0] - result.angles[0, 0]

    inside, outside = turn("speed"), turn("target")
    assert inside.max() > 14.0
    assert outside.max() <= 13.0
    assert abs(outside[-1] - 10.0) < 0.5
