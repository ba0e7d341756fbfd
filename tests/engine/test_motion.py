"""The motion: interpolation through the keyframes and validation against a robot."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.errors import MotionError
from engine.motion import CUBIC, LINEAR, Motion, interpolate, phase_of, validate_motion
from engine.robot import load_robot


@pytest.fixture(scope="module", params=["khr1-21", "khr1"])
def robot(request):
    return load_robot(request.param)


def small_motion(robot, order: int = LINEAR) -> Motion:
    """Three phases from home with small offsets, inside every joint limit."""
    rng = np.random.default_rng(7)
    home = robot.joints.home
    theta = np.stack([home] + [home + np.radians(rng.uniform(-4, 4, home.shape)) for _ in range(3)])
    theta = np.clip(theta, robot.joints.lower, robot.joints.upper)
    support = ("left_foot", "right_foot", "left_foot")
    return Motion(robot.name, robot.joints.names, theta, [0.3, 0.25, 0.45], support, order=order)


@pytest.mark.parametrize("order", [LINEAR, CUBIC])
def test_interpolation_hits_every_keyframe_exactly(robot, order):
    motion = small_motion(robot, order)
    np.testing.assert_array_equal(interpolate(motion, motion.times), motion.theta)


def test_linear_interpolation_is_the_straight_line_between_keyframes(robot):
    motion = small_motion(robot)
    t = motion.times[1] + 0.3 * motion.tau[1]
    expected = motion.theta[1] + 0.3 * (motion.theta[2] - motion.theta[1])
    np.testing.assert_allclose(interpolate(motion, np.array([t]))[0], expected, atol=1e-15)
    cubic = dataclasses.replace(motion, order=CUBIC)
    s = 0.3**2 * (3 - 2 * 0.3)
    expected = motion.theta[1] + s * (motion.theta[2] - motion.theta[1])
    np.testing.assert_allclose(interpolate(cubic, np.array([t]))[0], expected, atol=1e-15)


def test_interpolation_holds_the_end_poses_outside_the_motion(robot):
    motion = small_motion(robot)
    q = interpolate(motion, np.array([-1.0, motion.duration + 2.0]))
    np.testing.assert_array_equal(q, motion.theta[[0, -1]])
    np.testing.assert_array_equal(phase_of(motion, np.array([-1.0, 0.0, 0.3, 5.0])), [0, 0, 1, 2])


def test_a_valid_motion_passes_and_equal_motions_compare_equal(robot):
    motion = small_motion(robot)
    validate_motion(motion, robot)
    assert motion == small_motion(robot)
    assert motion != dataclasses.replace(motion, tau=motion.tau * 2)


def with_angle(motion: Motion, k: int, joint: str, value: float) -> Motion:
    theta = motion.theta.copy()
    theta[k, motion.joints.index(joint)] = value
    return dataclasses.replace(motion, theta=theta)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: with_angle(m, 2, "left_knee", np.nan), "keyframe 2, joint left_knee: angle nan"),
        (lambda m: with_angle(m, 1, "head_yaw", np.inf), "keyframe 1, joint head_yaw: angle inf"),
        (
            lambda m: with_angle(m, 3, "left_knee", np.radians(30.0)),
            r"keyframe 3, joint left_knee: angle 30° \(0.523599 rad\) outside its limits "
            r"\[-95°, 0°\]",
        ),
        (
            lambda m: with_angle(m, 0, "right_shoulder_roll", np.radians(-1.0)),
            "keyframe 0, joint right_shoulder_roll: angle -1°",
        ),
        (lambda m: dataclasses.replace(m, tau=[0.3, 0.0, 0.4]), "keyframe 2: tau 0.0 s must be"),
        (lambda m: dataclasses.replace(m, tau=[0.3, 0.2, -0.4]), "keyframe 3: tau -0.4 s"),
        (lambda m: dataclasses.replace(m, tau=[np.nan, 0.2, 0.4]), "keyframe 1: tau nan s"),
        (
            lambda m: dataclasses.replace(m, support=("left_foot", "left_toe", "left_foot")),
            "keyframe 2: unknown support segment 'left_toe'",
        ),
        (lambda m: dataclasses.replace(m, robot="khr2"), "motion is for robot 'khr2'"),
    ],
)
def test_bad_motions_are_refused_naming_keyframe_joint_and_value(robot, change, message):
    with pytest.raises(MotionError, match=message):
        validate_motion(change(small_motion(robot)), robot)


def test_every_problem_is_listed(robot):
    motion = with_angle(small_motion(robot), 1, "left_knee", 1.0)
    motion = with_angle(motion, 2, "head_yaw", np.nan)
    with pytest.raises(
        MotionError, match="keyframe 1, joint left_knee.*keyframe 2, joint head_yaw"
    ):
        validate_motion(motion, robot)


def test_wrong_joint_count_names_or_order_are_refused(robot):
    motion = small_motion(robot)
    names = list(robot.joints.names)
    fewer = Motion(robot.name, names[:-1], motion.theta[:, :-1], motion.tau, motion.support)
    with pytest.raises(
        MotionError, match=f"has {len(names) - 1} joints.*missing \\['{names[-1]}'\\]"
    ):
        validate_motion(fewer, robot)
    renamed = dataclasses.replace(motion, joints=["neck", *names[1:]])
    with pytest.raises(MotionError, match="unknown joint 'neck'"):
        validate_motion(renamed, robot)
    swapped = dataclasses.replace(motion, joints=[names[1], names[0], *names[2:]])
    with pytest.raises(MotionError, match=f"column 0: '{names[1]}' where '{names[0]}' belongs"):
        validate_motion(swapped, robot)


def test_the_other_variant_is_a_mismatch():
    khr1, khr1_21 = load_robot("khr1"), load_robot("khr1-21")
    with pytest.raises(MotionError, match="motion is for robot 'khr1', not 'khr1-21'"):
        validate_motion(small_motion(khr1), khr1_21)


def test_malformed_shapes_are_refused_on_construction():
    with pytest.raises(MotionError, match="need 1 intervals"):
        Motion("khr1", ("a",), np.zeros((2, 1)), [0.1, 0.2], ("x",))
    with pytest.raises(MotionError, match="order must be 1 or 3"):
        Motion("khr1", ("a",), np.zeros((2, 1)), [0.1], ("x",), order=2)
