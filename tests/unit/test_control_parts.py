"""Controller parts: weight ramps, required-point glide, Procrustes, zoom, PID, limits and motions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lookout.control.config import AxisLimits, CameraIntrinsics, PidGains
from lookout.control.geometry import angle_error, angle_screen, rotate_point, screen_angle
from lookout.control.limits import clamp_speed, joint_soft_stop, slew
from lookout.control.motions import BankDriver, PanDriver, Shake, wrap_deg
from lookout.control.pid import Pid
from lookout.control.procrustes import weighted_mean, weighted_translation
from lookout.control.request import PanMotion
from lookout.control.required import RequiredPointFilter
from lookout.control.weights import WeightRamp, smoothstep
from lookout.control.zoom import nearest_level, scale_point, zoom_scale


def test_smoothstep_ends_flat() -> None:
    assert smoothstep(0.0) == 0.0
    assert smoothstep(1.0) == 1.0
    assert smoothstep(0.5) == 0.5
    eps = 1e-4
    assert smoothstep(eps) / eps < 1e-3
    assert (1.0 - smoothstep(1.0 - eps)) / eps < 1e-3
    assert smoothstep(-1.0) == 0.0
    assert smoothstep(2.0) == 1.0


def test_weight_ramps_up_and_down_continuously() -> None:
    ramp, dt, ramp_s = WeightRamp(), 0.05, 0.8
    ups = [ramp.step(True, ramp_s, dt) for _ in range(20)]
    downs = [ramp.step(False, ramp_s, dt) for _ in range(20)]
    series = [0.0, *ups, *downs]
    steps = np.abs(np.diff(series))
    assert steps.max() <= 1.5 * dt / ramp_s + 1e-9  # smoothstep's steepest slope is 1.5
    assert ups[15] == 1.0
    assert ups[14] < 1.0
    assert downs[-1] == 0.0


def test_binary_weight_jumps() -> None:
    ramp = WeightRamp(binary=True)
    assert ramp.step(True, 0.8, 0.05) == 1.0
    assert ramp.step(False, 0.8, 0.05) == 0.0


def test_weighted_translation_is_the_weighted_mean_difference() -> None:
    a = [(0.6, 0.5), (0.2, 0.4)]
    r = [(0.5, 0.5), (0.3, 0.5)]
    t = weighted_translation(a, r, [3.0, 1.0])
    assert t == pytest.approx(((3 * 0.1 - 0.1) / 4, (0.0 - 0.1) / 4))
    assert weighted_mean(a, [1.0, 1.0]) == pytest.approx((0.4, 0.45))


def test_zero_weights_give_no_error() -> None:
    assert weighted_translation([(0.9, 0.9)], [(0.5, 0.5)], [0.0]) is None
    assert weighted_translation([], [], []) is None
    assert weighted_mean([(0.9, 0.9)], [0.0]) == (0.5, 0.5)


def test_weighted_translation_rejects_mismatched_inputs() -> None:
    with pytest.raises(ValueError, match="one weight"):
        weighted_translation([(0.5, 0.5)], [], [1.0])


def test_required_point_glides_and_settles_in_the_transition() -> None:
    filt, dt = RequiredPointFilter((0.3, 0.5)), 1 / 30
    path = [filt.update((0.7, 0.5), 1.5, dt) for _ in range(45)]
    xs = np.array([0.3] + [p[0] for p in path])
    assert np.all(np.diff(xs) >= 0.0)  # critically damped: no overshoot
    assert np.abs(np.diff(xs)).max() < 0.02  # no jump
    assert abs(xs[-1] - 0.7) <= 0.05 * 0.4 + 1e-6  # 95 % after transition_s
    speeds = np.diff(xs) / dt
    omega = 4.744 / 1.5
    assert abs(speeds[0]) < 0.2 * speeds.max()  # starts from rest: velocity continuous too
    assert np.abs(np.diff(speeds)).max() <= omega**2 * 0.4 * dt  # acceleration bounded by w^2 * step


def test_required_point_is_exact_at_any_step_size() -> None:
    coarse, fine = RequiredPointFilter((0.0, 0.0)), RequiredPointFilter((0.0, 0.0))
    for _ in range(10):
        coarse.update((1.0, 1.0), 1.0, 0.1)
    for _ in range(100):
        fine.update((1.0, 1.0), 1.0, 0.01)
    assert coarse.point == pytest.approx(fine.point, abs=1e-9)


def test_zoom_scale_from_intrinsics() -> None:
    cam = CameraIntrinsics(hfov_deg=60.0, vfov_deg=40.0)
    assert zoom_scale(cam, cam, 1.0) == pytest.approx((1.0, 1.0))
    assert zoom_scale(cam, cam, 2.0) == pytest.approx((0.5, 0.5))
    narrow = CameraIntrinsics(hfov_deg=30.0, vfov_deg=20.0)
    sx, sy = zoom_scale(cam, narrow, 1.5)
    assert sx == pytest.approx(math.tan(math.radians(15)) / 1.5 / math.tan(math.radians(30)))
    assert sy == pytest.approx(math.tan(math.radians(10)) / 1.5 / math.tan(math.radians(20)))
    assert scale_point((0.7, 0.3), (0.5, 0.5)) == pytest.approx((0.6, 0.4))
    assert scale_point((0.5, 0.5), (0.2, 0.9)) == (0.5, 0.5)


def test_zoom_snaps_to_an_attainable_level() -> None:
    levels = (1.0, 1.5, 2.0)
    assert nearest_level(1.4, levels) == 1.5
    assert nearest_level(3.0, levels) == 2.0
    assert nearest_level(0.5, levels) == 1.0


def test_screen_to_angle_is_pinhole() -> None:
    half = math.tan(math.radians(30.0))
    assert screen_angle(0.5, half) == 0.0
    assert screen_angle(1.0, half) == pytest.approx(30.0)
    assert screen_angle(0.0, half) == pytest.approx(-30.0)
    assert angle_error(0.75, 0.5, half) == pytest.approx(math.degrees(math.atan(0.5 * half)))
    assert angle_error(0.4, 0.6, half) < 0.0
    assert angle_screen(screen_angle(0.83, half), half) == pytest.approx(0.83)


def test_turning_right_moves_still_points_left() -> None:
    halves = (math.tan(math.radians(30.0)), math.tan(math.radians(20.0)))
    x, y = rotate_point((0.5, 0.5), (30.0, -20.0), halves)
    assert (x, y) == pytest.approx((0.0, 1.0))
    assert rotate_point((0.3, 0.6), (0.0, 0.0), halves) == pytest.approx((0.3, 0.6))


def test_pid_terms() -> None:
    pid = Pid(PidGains(kp=2.0, ki=0.5, kd=0.0))
    assert pid.update(1.0, 0.1, 100.0) == pytest.approx(2.0 + 0.05)
    assert pid.update(1.0, 0.1, 100.0) == pytest.approx(2.0 + 0.10)
    pid.reset()
    assert pid.update(0.0, 0.1, 100.0) == 0.0


def test_pid_integral_is_clamped_and_does_not_wind_up() -> None:
    pid = Pid(PidGains(kp=0.0, ki=10.0, kd=0.0, integral_limit_dps=5.0))
    for _ in range(100):
        out = pid.update(1.0, 0.1, 100.0)
    assert out == pytest.approx(5.0)
    saturated = Pid(PidGains(kp=10.0, ki=1.0, kd=0.0))
    for _ in range(100):
        assert saturated.update(5.0, 0.1, 20.0) == 20.0
    # Having sat at the limit, the integral did not grow: the output drops at once with the error.
    assert saturated.update(-0.5, 0.1, 20.0) < 0.0


def test_pid_derivative_is_filtered_and_skips_the_first_sample() -> None:
    pid = Pid(PidGains(kp=0.0, ki=0.0, kd=1.0, derivative_tau_s=0.1))
    assert pid.update(5.0, 0.1, 100.0) == 0.0  # no kick from the first error
    first = pid.update(6.0, 0.1, 100.0)
    assert 0.0 < first < 10.0  # raw derivative 10 deg/s, low-passed


LIMITS = AxisLimits(
    max_speed_dps=50.0, max_accel_dps2=100.0, joint_range_deg=(-30.0, 30.0), soft_zone_deg=10.0
)


def test_speed_and_acceleration_limits() -> None:
    assert clamp_speed(80.0, LIMITS) == 50.0
    assert clamp_speed(-80.0, LIMITS) == -50.0
    assert slew(40.0, 0.0, LIMITS, 0.1) == pytest.approx(10.0)
    assert slew(-40.0, 0.0, LIMITS, 0.1) == pytest.approx(-10.0)
    assert slew(5.0, 0.0, LIMITS, 0.1) == 5.0


def test_joint_soft_stop() -> None:
    assert joint_soft_stop(10.0, 0.0, LIMITS) == 10.0
    assert joint_soft_stop(10.0, 25.0, LIMITS) == pytest.approx(5.0)
    assert joint_soft_stop(10.0, 31.0, LIMITS) == 0.0
    assert joint_soft_stop(-10.0, 31.0, LIMITS) == -10.0  # away from the limit is free
    assert joint_soft_stop(-10.0, -25.0, LIMITS) == pytest.approx(-5.0)
    assert joint_soft_stop(10.0, None, LIMITS) == 10.0
    free = AxisLimits(max_speed_dps=50.0, max_accel_dps2=100.0)
    assert joint_soft_stop(10.0, 1000.0, free) == 10.0


def test_pan_reaches_its_goal_on_a_profile() -> None:
    motion = PanMotion(yaw_deg=-30.0, pitch_deg=10.0, speed_dps=20.0)
    pan, dt = PanDriver(motion, (5.0, 0.0), accel_dps2=30.0, settle_gain=2.0), 0.02
    angles = np.array([5.0, 0.0])
    top = 0.0
    for _ in range(600):
        speeds = np.array(pan.speeds((angles[0], angles[1])))
        top = max(top, float(np.hypot(*speeds)))
        if np.any(speeds):
            assert speeds[1] / speeds[0] == pytest.approx(10.0 / -30.0)  # straight line, arrive together
        angles = angles + speeds * dt
    assert angles == pytest.approx([-25.0, 10.0], abs=0.05)
    assert top <= 20.0 + 1e-9


def test_pan_goal_wraps_around() -> None:
    assert wrap_deg(190.0) == pytest.approx(-170.0)
    pan = PanDriver(PanMotion(20.0, 0.0, 10.0), (170.0, 0.0), accel_dps2=30.0, settle_gain=2.0)
    assert pan.speeds((-175.0, 0.0))[0] > 0.0  # 5 deg more to the right, across +-180


def test_bank_smooths_and_clamps() -> None:
    bank = BankDriver(smoothing_s=0.5)
    for _ in range(100):
        bank.observe(0.3, 0.05)
    assert bank.lateral_g == pytest.approx(0.3, abs=1e-3)
    assert bank.target_roll(1.0, 40.0, 20.0) == pytest.approx(12.0, abs=0.05)
    assert bank.target_roll(5.0, 40.0, 20.0) == 20.0
    assert bank.target_roll(-5.0, 40.0, 20.0) == -20.0


def test_shake_is_seeded_smooth_and_unit_rms() -> None:
    t = np.arange(0.0, 120.0, 0.01)
    a = np.array([Shake(4).sample(float(x)) for x in t])
    assert np.array_equal(a[:50], np.array([Shake(4).sample(float(x)) for x in t[:50]]))
    assert not np.allclose(a[:50], np.array([Shake(5).sample(float(x)) for x in t[:50]]))
    rms = np.sqrt((a**2).mean(axis=0))
    assert rms == pytest.approx([1.0, 1.0, 1.0], abs=0.15)
    assert np.abs(np.diff(a, axis=0)).max() / 0.01 < 40.0  # smooth: bounded rate of change


def test_required_point_follows_a_moving_target_without_lag() -> None:
    filt, dt, speed = RequiredPointFilter((0.2, 0.5)), 0.1, 0.05
    for k in range(1, 60):
        point = filt.update((0.2 + speed * k * dt, 0.5), 1.0, dt, (speed, 0.0))
    assert point[0] == pytest.approx(0.2 + speed * 59 * dt, abs=1e-6)
    assert filt.velocity[0] == pytest.approx(speed)
    lagging = RequiredPointFilter((0.2, 0.5))
    for k in range(1, 60):
        late = lagging.update((0.2 + speed * k * dt, 0.5), 1.0, dt)
    assert point[0] - late[0] > 0.015  # without the target's velocity it trails by ~2 speed / w
