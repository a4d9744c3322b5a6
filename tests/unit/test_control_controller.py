"""The controller end to end on hand-made observations: signs, transitions, ablations, motions, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lookout.control.config import CameraIntrinsics, ControllerConfig
from lookout.control.controller import Controller, ControlOutput
from lookout.control.geometry import angle_screen
from lookout.control.request import ControlRequest, FramingTarget, PanMotion
from lookout.gimbal.interface import Telemetry
from lookout.observations import ActorObservation, FrameObservation
from tests.unit.control_harness import run_loop

FRAME = (640, 360)
DT = 0.1


def obs(t: float, **points: tuple[float, float] | None) -> FrameObservation:
    """An observation with each named actor's tracked point at the given screen point (None: lost)."""
    actors = {}
    for name, p in points.items():
        if p is None:
            actors[name] = ActorObservation(name, None, "lost")
        else:
            w, h = 20.0, 80.0
            actors[name] = ActorObservation(name, (p[0] * FRAME[0] - w / 2, p[1] * FRAME[1] - 0.2 * h, w, h))
    return FrameObservation(t, FRAME, actors)


def frame(*targets: tuple[str, tuple[float, float]], **kw: float) -> ControlRequest:
    """A frame request on these (actor, required point) pairs."""
    framing = tuple(FramingTarget(a, at, (0.05, 0.05)) for a, at in targets)
    return ControlRequest(kind="frame", targets=framing, **kw)  # type: ignore[arg-type]


def speeds(outs: list[ControlOutput]) -> np.ndarray:
    return np.array([(o.speed.yaw_dps, o.speed.pitch_dps, o.speed.roll_dps) for o in outs])


def test_manual_mode_releases_with_zero_speed() -> None:
    c = Controller()
    c.update(0.0, frame(("a", (0.5, 0.5))), obs(0.0, a=(0.9, 0.5)))
    out = c.update(0.1, None, obs(0.1, a=(0.9, 0.5)))
    assert out.release
    assert out.speed.yaw_dps == out.speed.pitch_dps == out.speed.roll_dps == 0.0
    again = c.update(0.2, frame(("a", (0.5, 0.5))), obs(0.2, a=(0.9, 0.5)))
    assert not again.release
    assert again.speed.yaw_dps == 0.0


@pytest.mark.parametrize("ablation", ["none", "standard", "binary-weights"])
def test_error_signs_follow_the_convention(ablation: str) -> None:
    c = Controller(ControllerConfig(ablation=ablation))  # type: ignore[arg-type]
    outs = [c.update(k * DT, frame(("a", (0.5, 0.5))), obs(k * DT, a=(0.8, 0.3))) for k in range(20)]
    assert outs[-1].speed.yaw_dps > 0.0  # actor right of its required point: turn right
    assert outs[-1].speed.pitch_dps < 0.0  # actor above: turn up
    assert outs[-1].debug.error is not None
    assert outs[-1].debug.error[0] > 0.0


def test_unseen_actor_gives_no_motion() -> None:
    c = Controller()
    outs = [c.update(k * DT, frame(("a", (0.5, 0.5))), obs(k * DT, a=None)) for k in range(10)]
    assert np.all(speeds(outs) == 0.0)
    assert outs[-1].debug.error is None


def test_zoom_scales_required_points_about_the_centre() -> None:
    c = Controller()
    out = c.update(0.0, frame(("a", (0.7, 0.3)), zoom=2.0), obs(0.0, a=(0.5, 0.5)))
    assert out.debug.required["a"] == pytest.approx((0.6, 0.4))
    fixed = Controller(ControllerConfig(scale_required_for_zoom=False))
    out = fixed.update(0.0, frame(("a", (0.7, 0.3)), zoom=2.0), obs(0.0, a=(0.5, 0.5)))
    assert out.debug.required["a"] == pytest.approx((0.7, 0.3))
    star = ControllerConfig(
        guide=CameraIntrinsics(hfov_deg=90.0, vfov_deg=60.0),
        star=CameraIntrinsics(hfov_deg=45.0, vfov_deg=30.0),
    )
    out = Controller(star).update(0.0, frame(("a", (1.0, 0.5)), zoom=1.5), obs(0.0, a=(0.5, 0.5)))
    assert 0.5 < out.debug.required["a"][0] < 0.75  # the star frame at 1.5x is a small centre crop


def test_weights_ramp_on_appearance_and_disappearance() -> None:
    c, cfg = Controller(), ControllerConfig()
    request = frame(("a", (0.5, 0.5)))
    points = [None] * 3 + [(0.6, 0.5)] * 15 + [None] * 60  # the framing low-pass tails off over ~3 s
    outs = [c.update(k * DT, request, obs(k * DT, a=p)) for k, p in enumerate(points)]
    w = np.array([o.debug.weights.get("a", 0.0) for o in outs])
    assert w[2] == 0.0
    assert w.max() == 1.0
    up, down = np.diff(w[2:18]), np.diff(w[17:])
    assert up.max() <= 1.5 * DT / cfg.appear_s + 1e-9
    assert -down.min() <= 1.5 * DT / cfg.disappear_s + 1e-9
    assert w[-1] == 0.0
    yaw = speeds(outs)[:, 0]
    assert np.abs(np.diff(yaw)).max() <= cfg.yaw.max_accel_dps2 * DT + 1e-9
    assert yaw[-1] == 0.0  # a lost lone actor fades the motion out


def test_an_actor_seen_from_the_start_has_full_weight() -> None:
    out = Controller().update(0.0, frame(("a", (0.5, 0.5))), obs(0.0, a=(0.6, 0.5)))
    assert out.debug.weights["a"] == 1.0
    assert out.speed.yaw_dps == 0.0  # the speed still fades in from rest


def test_behavior_change_hands_over_between_actors_without_speed_step() -> None:
    c = Controller()
    first = frame(("a", (0.5, 0.5)), transition_s=1.5)
    second = frame(("b", (0.5, 0.5)), transition_s=1.5)
    outs = []
    for k in range(60):
        t = k * DT
        request, changed = (first, False) if k < 20 else (second, k == 20)
        outs.append(c.update(t, request, obs(t, a=(0.65, 0.5), b=(0.3, 0.5)), behavior_changed=changed))
    yaw = speeds(outs)[:, 0]
    assert yaw[19] > 0.0
    assert yaw[-1] < 0.0
    assert np.abs(np.diff(yaw)).max() <= ControllerConfig().yaw.max_accel_dps2 * DT + 1e-9
    wa = [o.debug.weights.get("a", 0.0) for o in outs[20:]]
    wb = [o.debug.weights.get("b", 0.0) for o in outs[20:]]
    assert np.abs(np.diff(wa)).max() < 0.2
    assert np.abs(np.diff(wb)).max() < 0.2
    assert wa[-1] == 0.0
    assert wb[-1] == 1.0


def test_required_points_glide_across_a_behavior_change() -> None:
    c = Controller()
    outs = []
    for k in range(40):
        t = k * DT
        request = frame(("a", (0.3, 0.5))) if k < 10 else frame(("a", (0.7, 0.5)))
        outs.append(c.update(t, request, obs(t, a=(0.5, 0.5)), behavior_changed=k == 10))
    xs = np.array([o.debug.required["a"][0] for o in outs])
    assert xs[9] == pytest.approx(0.3)
    assert xs[-1] == pytest.approx(0.7, abs=0.01)
    assert np.abs(np.diff(xs)).max() < 0.1


def test_velocity_fades_from_a_pan_into_framing() -> None:
    c = Controller()
    pan = ControlRequest(
        kind="pan", pan=PanMotion(yaw_deg=150.0, pitch_deg=0.0, speed_dps=20.0), transition_s=1.0
    )
    outs, yaw_angle = [], 0.0
    for k in range(80):
        t = k * DT
        request = pan if k < 40 else frame(("a", (0.5, 0.5)))
        tel = Telemetry(t, (0.0, 0.0, yaw_angle), (0.0, 0.0, yaw_angle))
        outs.append(c.update(t, request, obs(t, a=(0.5, 0.5)), tel, behavior_changed=k == 40))
        yaw_angle += outs[-1].speed.yaw_dps * DT
    yaw = speeds(outs)[:, 0]
    assert yaw[39] == pytest.approx(20.0, abs=0.5)  # cruising
    assert np.abs(np.diff(yaw)).max() <= ControllerConfig().yaw.max_accel_dps2 * DT + 1e-9
    assert yaw[41] > 10.0  # still mostly the pan's speed right after the change: faded, not cut
    assert outs[40].debug.fade == 0.0
    assert outs[55].debug.fade == 1.0


def test_pan_turns_by_the_requested_angle_from_its_start() -> None:
    c = Controller()
    pan = ControlRequest(kind="pan", pan=PanMotion(yaw_deg=-30.0, pitch_deg=5.0, speed_dps=15.0))
    yaw, pitch = 10.0, 0.0
    for k in range(150):
        t = k * DT
        tel = Telemetry(t, (0.0, pitch, yaw), (0.0, pitch, yaw))
        out = c.update(t, pan, obs(t), tel)
        assert abs(out.speed.yaw_dps) <= 15.0 + 1e-9
        yaw += out.speed.yaw_dps * DT
        pitch += out.speed.pitch_dps * DT
    assert (yaw, pitch) == pytest.approx((-20.0, 5.0), abs=0.2)


def test_pan_without_telemetry_dead_reckons() -> None:
    c = Controller()
    pan = ControlRequest(kind="pan", pan=PanMotion(yaw_deg=12.0, pitch_deg=0.0, speed_dps=10.0))
    total = sum(c.update(k * DT, pan, obs(k * DT)).speed.yaw_dps * DT for k in range(100))
    assert total == pytest.approx(12.0, abs=0.2)


def test_hold_decelerates_to_zero() -> None:
    c = Controller()
    pan = ControlRequest(kind="pan", pan=PanMotion(yaw_deg=90.0, pitch_deg=0.0, speed_dps=30.0))
    hold = ControlRequest(kind="hold", transition_s=1.0)
    outs = [
        c.update(k * DT, pan if k < 30 else hold, obs(k * DT), behavior_changed=k == 30) for k in range(70)
    ]
    yaw = speeds(outs)[:, 0]
    assert yaw[29] > 25.0
    assert yaw[-1] == 0.0
    assert np.all(np.diff(yaw[30:]) <= 1e-9)  # only slowing down
    assert np.abs(np.diff(yaw)).max() <= ControllerConfig().yaw.max_accel_dps2 * DT + 1e-9


def test_bank_rolls_with_lateral_acceleration() -> None:
    c = Controller()
    bank = ControlRequest(kind="bank", bank_gain=0.5)
    roll, outs = 0.0, []
    for k in range(100):
        t = k * DT
        r = math.radians(roll)  # gravity on the pitch (lateral) axis as the camera rolls, plus the turn
        tel = Telemetry(t, (roll, 0.0, 0.0), (roll, 0.0, 0.0), acc=(0.0, math.sin(r) + 0.4, math.cos(r)))
        outs.append(c.update(t, bank, obs(t), tel))
        roll += outs[-1].speed.roll_dps * DT
    assert roll == pytest.approx(0.5 * 40.0 * 0.4, abs=0.3)
    assert np.all(speeds(outs)[:, :2] == 0.0)


def test_bank_holds_level_with_the_camera_pitched_and_no_turn() -> None:
    """Gravity alone (camera pitched 30 deg, still) is no turn: bank must not roll."""
    c = Controller()
    bank = ControlRequest(kind="bank", bank_gain=1.0)
    roll = 0.0
    for k in range(100):
        t = k * DT
        r, p = math.radians(roll), math.radians(30.0)
        acc = (-math.sin(p), math.sin(r) * math.cos(p), math.cos(r) * math.cos(p))  # the emulator's model
        out = c.update(t, bank, obs(t), Telemetry(t, (roll, 30.0, 0.0), (roll, 30.0, 0.0), acc=acc))
        roll += out.speed.roll_dps * DT
    assert abs(roll) < 0.1


@pytest.mark.parametrize(("yaw_deg", "start"), [(180.0, 10.0), (-270.0, 10.0), (360.0, -170.0)])
def test_pan_turns_the_signed_angle_without_wrapping(yaw_deg: float, start: float) -> None:
    """180 turns right by 180, -270 left by 270, 360 a full turn; the IMU yaw it reads wraps at 180."""
    c = Controller()
    pan = ControlRequest(kind="pan", pan=PanMotion(yaw_deg=yaw_deg, pitch_deg=0.0, speed_dps=60.0))
    turned, first = 0.0, None
    for k in range(300):
        t = k * DT
        wrapped = (start + turned + 180.0) % 360.0 - 180.0
        out = c.update(t, pan, obs(t), Telemetry(t, (0.0, 0.0, wrapped), (0.0, 0.0, wrapped)))
        if first is None and out.speed.yaw_dps != 0.0:
            first = out.speed.yaw_dps
        turned += out.speed.yaw_dps * DT
    assert first is not None
    assert math.copysign(1.0, first) == math.copysign(1.0, yaw_deg)
    assert turned == pytest.approx(yaw_deg, abs=0.5)


def test_a_repeated_timestamp_does_not_skip_the_weight_ramp() -> None:
    c = Controller()
    c.update(0.0, frame(("a", (0.5, 0.5))), obs(0.0, a=(0.5, 0.5)))
    c.update(0.1, frame(("a", (0.5, 0.5))), obs(0.1, a=(0.5, 0.5)))
    both = frame(("a", (0.5, 0.5)), ("b", (0.5, 0.5)))
    for t in (0.1, 0.05):  # the same timestamp again, then one from the past
        out = c.update(t, both, obs(t, a=(0.5, 0.5), b=(0.6, 0.5)))
        assert out.debug.weights["b"] == 0.0


def test_shake_is_seeded_and_adds_motion() -> None:
    request = frame(("a", (0.5, 0.5)), shake=1.0)
    runs = []
    for seed in (1, 1, 2):
        c = Controller(seed=seed)
        runs.append(speeds([c.update(k * DT, request, obs(k * DT, a=(0.5, 0.5))) for k in range(60)]))
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])
    assert np.sqrt((runs[0][20:, 0] ** 2).mean()) > 1.0


def test_speed_limit_and_joint_soft_stop() -> None:
    c = Controller()
    pitch_hi = ControllerConfig().pitch.joint_range_deg[1]  # type: ignore[index]
    outs = []
    for k in range(60):
        t = k * DT
        joint = pitch_hi - 2.0 if k >= 40 else 0.0
        tel = Telemetry(t, (0.0, joint, 0.0), (0.0, joint, 0.0))
        outs.append(c.update(t, frame(("a", (0.5, 0.0))), obs(t, a=(1.0, 1.0)), tel))
    s = speeds(outs)
    cfg = ControllerConfig()
    assert np.abs(s[:, 0]).max() <= cfg.yaw.max_speed_dps
    assert np.abs(s[:, 1]).max() <= cfg.pitch.max_speed_dps
    assert s[39, 1] > 0.0
    assert s[45, 1] <= s[39, 1] * 2.0 / cfg.pitch.soft_zone_deg + 1e-9  # 2 deg left of a 10 deg soft zone


def test_standard_ablation_passes_raw_points() -> None:
    c = Controller(ControllerConfig(ablation="standard"))
    out = c.update(0.0, frame(("a", (0.5, 0.5))), obs(0.0, a=(0.62, 0.4)))
    out = c.update(0.1, frame(("a", (0.5, 0.5))), obs(0.1, a=(0.7, 0.4)))
    assert out.debug.augmented["a"] == pytest.approx(out.debug.tracked["a"])
    assert out.debug.weights["a"] == 1.0
    assert not out.debug.h


def test_binary_weights_ablation_jumps() -> None:
    c = Controller(ControllerConfig(ablation="binary-weights"))
    outs = [
        c.update(k * DT, frame(("a", (0.5, 0.5))), obs(k * DT, a=(0.6, 0.5) if k < 5 else None))
        for k in range(10)
    ]
    assert {o.debug.weights.get("a", 0.0) for o in outs} == {0.0, 1.0}
    assert outs[1].debug.h["a"][0] > 0.0  # leniency still on


def test_a_long_gap_between_updates_is_clamped() -> None:
    c = Controller()
    c.update(0.0, frame(("a", (0.5, 0.5))), obs(0.0, a=(0.6, 0.5)))
    out = c.update(100.0, frame(("a", (0.5, 0.5))), obs(100.0, a=(0.6, 0.5)))
    assert abs(out.speed.yaw_dps) <= ControllerConfig().yaw.max_accel_dps2 * ControllerConfig().max_dt_s


def test_leniency_keeps_the_camera_still_for_small_moves() -> None:
    def fidget(t: float) -> tuple[float, float]:
        return 3.0 * np.sin(3.0 * t), 0.5 * np.sin(0.7 * t)  # inside a 0.2 x 0.2 ellipse (10 x 6 deg)

    still = run_loop("none", walk=fidget, leniency=(0.2, 0.2), dropout=(0.0, 0.0), duration_s=20.0)
    eager = run_loop("standard", walk=fidget, leniency=(0.2, 0.2), dropout=(0.0, 0.0), duration_s=20.0)
    rms = [float(np.sqrt((r.speeds**2).sum(axis=1).mean())) for r in (still, eager)]
    assert rms[0] < 0.3 * rms[1]
    sweep = [float(np.ptp(r.angles[50:, 0])) for r in (still, eager)]
    assert sweep[0] < 0.35 * sweep[1]  # a Kalman filter, not a dead zone: the camera moves a little


def test_a_path_required_point_is_followed_and_a_zoom_change_glides() -> None:
    c = Controller()
    xs, k = [], 0
    for k in range(40):
        t = k * DT
        request = frame(("a", (0.3 + 0.01 * k, 0.5)), zoom=1.0 if k < 30 else 2.0)
        xs.append(c.update(t, request, obs(t, a=(0.5, 0.5))).debug.required["a"][0])
    assert xs[29] == pytest.approx(0.3 + 0.01 * 29, abs=0.01)  # moving point: no lag to speak of
    assert xs[30] == pytest.approx(xs[29] + 0.01, abs=0.01)  # zoom 2x: glides toward 0.5 + (x - 0.5) / 2
    assert np.abs(np.diff(xs)).max() < 0.03


def test_the_augmented_point_turns_with_the_camera() -> None:
    half = ControllerConfig().guide.half_tangents()[0]
    request = frame(("a", (0.5, 0.5)))
    gaps = []
    for compensate in (True, False):
        c = Controller(ControllerConfig(compensate_camera_rotation=compensate))
        for k in range(30):
            t, yaw = k * DT, float(k)
            tel = Telemetry(t, (0.0, 0.0, yaw), (0.0, 0.0, yaw))
            x = angle_screen(-yaw, half)  # a still actor drifts left on screen as the camera turns right
            out = c.update(t, request, obs(t, a=(x, 0.5)), tel)
        gaps.append(out.debug.augmented["a"][0] - out.debug.tracked["a"][0])
    assert abs(gaps[0]) < 0.005
    assert gaps[1] > 0.02  # without it the augmented point trails the camera's own motion


def test_non_finite_inputs_never_reach_the_gimbal() -> None:
    c = Controller()
    nan = float("nan")
    bad_box = FrameObservation(0.0, FRAME, {"a": ActorObservation("a", (nan, 10.0, 20.0, 80.0))})
    bad_tel = Telemetry(0.0, (nan, nan, nan), (0.0, 0.0, 0.0), acc=(nan, 0.0, 1.0))
    for k in range(20):
        t = k * DT
        observation = bad_box if k % 2 else obs(t, a=(0.7, 0.4))
        out = c.update(t, frame(("a", (0.5, 0.5))), observation, bad_tel if k % 3 else None)
        assert all(np.isfinite((out.speed.yaw_dps, out.speed.pitch_dps, out.speed.roll_dps)))
    assert out.speed.yaw_dps != 0.0


def test_a_behavior_change_is_seen_without_the_flag() -> None:
    c = Controller()
    outs = []
    for k in range(30):
        t = k * DT
        request = frame(("a", (0.5, 0.5))) if k < 10 else frame(("b", (0.5, 0.5)), transition_s=2.0)
        outs.append(c.update(t, request, obs(t, a=(0.6, 0.5), b=(0.4, 0.5))))
    assert outs[10].debug.fade == 0.0
    assert 0.0 < outs[20].debug.fade < 1.0
    moving = [
        c.update(k * DT, frame(("b", (0.3 + 0.01 * k, 0.5)), transition_s=2.0), obs(k * DT, b=(0.4, 0.5)))
        for k in range(30, 40)
    ]
    assert all(o.debug.fade == 1.0 for o in moving)  # a moving required point is the same behavior


def test_a_non_finite_request_stops_the_camera() -> None:
    c = Controller()
    for k in range(10):
        c.update(k * DT, frame(("a", (0.5, 0.5))), obs(k * DT, a=(0.8, 0.5)))
    before = c.update(1.0, frame(("a", (0.5, 0.5))), obs(1.0, a=(0.8, 0.5))).speed.yaw_dps
    outs = [
        c.update(1.0 + k * DT, frame(("a", (float("nan"), 0.5))), obs(1.0 + k * DT, a=(0.8, 0.5)))
        for k in range(1, 30)
    ]
    yaw = np.array([before] + [o.speed.yaw_dps for o in outs])
    assert np.all(np.isfinite(yaw))
    assert yaw[0] > 0.0
    assert np.all(np.diff(yaw) <= 1e-9)  # only slowing down, within the acceleration limit
    assert np.abs(np.diff(yaw)).max() <= ControllerConfig().yaw.max_accel_dps2 * DT + 1e-9
    assert yaw[-1] == 0.0


def test_an_uncertain_actor_is_held_like_a_lost_one_not_followed() -> None:
    def run(change_at: int, state: str) -> np.ndarray:
        c = Controller()
        outs = []
        for k in range(40):
            seen = obs(k * DT, a=(0.8, 0.3)).actors["a"]
            if k >= change_at and state == "uncertain":  # the tracker doubts the box is a's
                seen = ActorObservation("a", seen.box, "tracked", uncertain=True)
            elif k >= change_at:
                seen = ActorObservation("a", None, "lost")
            outs.append(
                c.update(k * DT, frame(("a", (0.5, 0.5))), FrameObservation(k * DT, FRAME, {"a": seen}))
            )
        return speeds(outs)

    followed, doubted, lost = run(40, "tracked"), run(10, "uncertain"), run(10, "lost")
    assert followed[-1, 0] > 1.0  # sure of a: the camera keeps turning toward it
    assert np.array_equal(doubted, lost)  # uncertain: exactly what it does when a is lost
    assert abs(doubted[-1, 0]) < 0.05 * followed[-1, 0]  # it winds down and holds


def test_an_actor_reacquired_far_away_ramps_in_anew() -> None:
    """The demo's spikes: back after a short loss 0.4 of the frame away (another person, re-identified),
    the actor kept its weight and the camera leapt; now it appears anew and its weight ramps from zero."""
    outs = {}
    for jump, limit in ((0.05, 0.15), (0.4, 0.15), (0.4, 10.0)):
        c = Controller(ControllerConfig(reacquire_jump=limit))
        points = [(0.5, 0.5)] * 20 + [None] * 2 + [(0.5 + jump, 0.5)] * 10
        request = frame(("a", (0.5, 0.5)))
        outs[jump, limit] = [c.update(k * DT, request, obs(k * DT, a=p)) for k, p in enumerate(points)]
    near, far, old = outs[0.05, 0.15], outs[0.4, 0.15], outs[0.4, 10.0]
    assert near[22].debug.weights["a"] > 0.8  # a short loss nearby: the weight carries on
    assert far[22].debug.weights["a"] < 0.05
    assert far[22].debug.augmented["a"][0] == pytest.approx(0.9, abs=0.01)  # a new augmented point there
    assert np.all(np.diff([o.debug.weights["a"] for o in far[22:]]) > 0.0)
    # The turn toward it eases in instead of leaping at the acceleration limit.
    assert np.all(speeds(far)[22:26, 0] < 0.5 * speeds(old)[22:26, 0])


def test_an_actor_back_after_a_longer_loss_may_have_walked_there() -> None:
    """group3_2, frame 78: back 0.25 of the frame from its held point after 0.6 s unseen, the actor had
    walked there (it was no re-identification); with reacquire_speed it keeps its faded weight instead of
    ramping in from zero."""
    c = Controller(ControllerConfig(reacquire_speed=0.5))
    points = [(0.5, 0.5)] * 20 + [None] * 6 + [(0.75, 0.5)] * 4
    request = frame(("a", (0.5, 0.5)))
    outs = [c.update(k * DT, request, obs(k * DT, a=p)) for k, p in enumerate(points)]
    assert outs[25].debug.weights["a"] > 0.3  # faded over the 0.6 s it was unseen, not gone
    assert outs[26].debug.weights["a"] > outs[25].debug.weights["a"]  # ramping back up, not restarted
    assert outs[26].debug.augmented["a"][0] < 0.7  # its augmented point moving on, not a new one at 0.75
