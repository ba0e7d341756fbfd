"""quantise_motion: the motion exactly as the board plays it, and the errors it reports."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import FormatError
from engine.formats.khr1 import channel_map, load_profile, quantise_motion
from engine.formats.khr1.rounding import round_along
from engine.motion import CUBIC, Motion
from tests.formats.conftest import sway_motion, two_pose_motion


@pytest.mark.parametrize("variant", ["khr1", "khr1_21"])
def test_rcb1_angles_become_whole_servo_degrees(request, variant):
    robot = request.getfixturevalue(variant)
    motion = sway_motion(robot, 5)
    played, report = quantise_motion(motion, robot, "hth-csv")
    servo = channel_map(robot).to_servo(played.theta)[:, channel_map(robot).used]
    np.testing.assert_allclose(servo, np.round(servo), atol=1e-9)
    assert report.max_angle_error_deg <= 0.5 + 1e-9
    keys = list(report.playback.key_pose)
    np.testing.assert_allclose(report.angle_error, played.theta[keys] - motion.theta)


def test_rcb3_angle_error_is_within_half_a_unit_away_from_the_limits(khr1):
    motion = sway_motion(khr1, 5)
    _, report = quantise_motion(motion, khr1, "rcb3")
    lo, hi = khr1.joints.lower, khr1.joints.upper
    inside = (motion.theta > lo + 0.01) & (motion.theta < hi - 0.01)
    err = np.degrees(np.abs(report.angle_error))
    assert 0 < err[inside].max() <= 0.5 * 90 / 256 + 1e-9
    assert err.max() <= 90 / 256 + 1e-9


@pytest.mark.parametrize("fmt", ["hth-csv", "rcb3"])
def test_a_joint_at_its_limit_stays_inside_it_after_quantisation(khr1_21, fmt):
    m = two_pose_motion(khr1_21, 0.2)
    theta = m.theta.copy()
    j = khr1_21.joints.index("right_hip_roll")  # limits −11…30°: −11° is not a whole RCB-3 unit
    theta[1, j] = khr1_21.joints.lower[j]
    theta[0, j] = khr1_21.joints.lower[j] + np.radians(0.3)
    played, report = quantise_motion(
        Motion(m.robot, m.joints, theta, m.tau, m.support), khr1_21, fmt
    )
    assert np.all(played.theta >= khr1_21.joints.lower - 1e-12)
    assert np.all(played.theta <= khr1_21.joints.upper + 1e-12)
    assert report.max_angle_error_deg <= (1.0 if fmt == "hth-csv" else 90 / 256) + 1e-9


def test_intervals_are_the_profile_durations_and_errors_are_reported(khr1):
    motion = sway_motion(khr1, 6)
    prof = load_profile("rcb1")
    played, report = quantise_motion(motion, khr1, "hth-csv", prof)
    servo = channel_map(khr1).to_servo(played.theta)[:, channel_map(khr1).used]
    moves = np.abs(np.diff(servo, axis=0)).max(axis=1)
    for i in range(played.n_phases):  # every pose, sub-poses included, plays by its code
        assert played.tau[i] == pytest.approx(prof.duration(report.poses.codes[i + 1], moves[i]))
    pb = report.playback
    np.testing.assert_allclose(played.times[list(pb.key_pose)], pb.played)
    np.testing.assert_allclose(report.tau_error, np.diff(pb.played) - motion.tau)
    assert np.all(np.abs(pb.time_error) <= pb.quantum + 1e-9)  # each keyframe within a quantum
    assert report.poses.codes[0] == prof.start_code
    assert len(report.summary()["keyframes"]) == motion.n_phases


def test_a_slow_keyframe_is_played_as_sub_poses_on_the_drawn_line(khr1):
    m = two_pose_motion(khr1, 2.0)  # 30° in 2 s: the slowest level plays 30° in 0.53 s
    played, report = quantise_motion(m, khr1, "hth-csv")
    pb = report.playback
    assert pb.parts[0] > 1 and played.n_phases == pb.parts[0]
    assert abs(played.duration - 2.0) <= pb.quantum[0]
    servo = channel_map(khr1).to_servo(played.theta)[:, channel_map(khr1).used]
    assert np.all(np.diff(servo, axis=0) * np.sign(servo[-1] - servo[0]) >= 0)  # monotone
    assert report.not_close() == []
    fast, rep = quantise_motion(two_pose_motion(khr1, 0.01), khr1, "hth-csv")  # too fast
    assert rep.not_close() == [1] and fast.n_phases == 1


def test_quantising_twice_changes_nothing(khr1_21):
    played, _ = quantise_motion(sway_motion(khr1_21, 6, seed=3), khr1_21, "rcb3")
    again, report = quantise_motion(played, khr1_21, "rcb3")
    np.testing.assert_allclose(again.theta, played.theta, atol=1e-12)
    np.testing.assert_allclose(again.tau, played.tau, atol=1e-12)
    assert report.max_tau_error_s < 1e-12


def test_the_board_plays_linearly_and_keeps_support(khr1):
    m = two_pose_motion(khr1, 0.3)
    cubic = Motion(m.robot, m.joints, m.theta, m.tau, m.support, order=CUBIC)
    played, report = quantise_motion(cubic, khr1, "rcb1-upload")
    assert played.order == 1 and played.support == m.support * report.playback.parts[0]
    assert played.meta["as_exported"] == "rcb1-upload"


def test_a_servo_beyond_0_to_180_is_refused_naming_keyframe_and_joint(khr1):
    m = two_pose_motion(khr1, 0.3)
    theta = m.theta.copy()
    theta[1, khr1.joints.index("left_shoulder_pitch")] = np.radians(-10)  # servo 5 − 10 = −5°
    bad = Motion(m.robot, m.joints, theta, m.tau, m.support)
    with pytest.raises(FormatError, match="keyframe 1, joint left_shoulder_pitch .channel 1."):
        quantise_motion(bad, khr1, "hth-csv")


def test_nan_and_wrong_variant_are_refused(khr1, khr1_21):
    m = two_pose_motion(khr1, 0.3)
    theta = m.theta.copy()
    theta[0, 2] = np.nan
    with pytest.raises(FormatError, match="keyframe 0"):
        quantise_motion(Motion(m.robot, m.joints, theta, m.tau, m.support), khr1, "hth-csv")
    with pytest.raises(FormatError, match="missing joints"):
        quantise_motion(two_pose_motion(khr1_21, 0.3), khr1, "hth-csv")
    with pytest.raises(FormatError, match="needs an rcb1 profile"):
        quantise_motion(m, khr1, "hth-csv", "rcb3")
    with pytest.raises(FormatError, match="unknown KHR-1 format"):
        quantise_motion(m, khr1, "vsq")


def _integrated_error(v, exact, h):
    e = v - exact
    return float(np.sum(h[:, None] / 3 * (e[:-1] ** 2 + e[:-1] * e[1:] + e[1:] ** 2)))


def test_sub_poses_are_rounded_along_the_line_not_each_to_its_nearest():
    rng = np.random.default_rng(1)
    exact = np.cumsum(rng.uniform(-1.5, 1.5, (12, 5)), axis=0) + 90.0  # slow ramps [deg]
    keep = np.zeros(12, dtype=bool)
    keep[[0, 5, 11]] = True  # keyframes: their nearest whole degree, fixed
    fixed = np.floor(exact + 0.5)
    h = rng.uniform(0.03, 0.18, 11)
    v = round_along(exact, fixed, keep, h, np.ones(5), np.full(11, 2.0))
    np.testing.assert_array_equal(v[keep], fixed[keep])
    assert np.all((v == np.floor(exact)) | (v == np.floor(exact) + 1) | keep[:, None])
    assert np.all(np.abs(np.diff(v, axis=0)) <= 2.0)  # within max_move, as nearest rounding is
    assert _integrated_error(v, exact, h) < _integrated_error(fixed, exact, h)
