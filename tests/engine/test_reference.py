"""Ψ_Kin: the kinematic reference with the unyielding segment held still per phase."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.errors import MotionError
from engine.kinematics import (
    initial_trunk_pose,
    kinematic_reference,
    reference_grid,
    sole_poses,
)
from engine.kinematics.rotations import exp_so3
from engine.motion import CUBIC, LINEAR, Motion
from engine.robot import load_robot

ROBOTS = ("khr1-21", "khr1")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return load_robot(request.param)


def walking_motion(robot, order: int = LINEAR) -> Motion:
    """Five phases alternating the support between the feet, with large leg and arm motion."""
    names = robot.joints.names
    home = robot.joints.home
    theta = np.tile(home, (6, 1))

    def add(k: int, joint: str, deg: float) -> None:
        theta[k, names.index(joint)] += np.radians(deg)

    add(1, "left_hip_roll", 6.0)
    add(1, "right_ankle_roll", -6.0)
    add(2, "left_hip_pitch", -20.0)
    add(2, "left_knee", 25.0)
    add(2, "left_shoulder_pitch", 40.0)
    add(3, "right_hip_pitch", -15.0)
    add(3, "left_knee", 10.0)
    add(4, "right_knee", 20.0)
    add(4, "right_shoulder_roll", 30.0)
    add(5, "head_yaw", 20.0)
    support = ("left_foot", "right_foot", "left_foot", "right_foot", "left_foot")
    return Motion(robot.name, names, theta, [0.3, 0.25, 0.4, 0.35, 0.3], support, order=order)


def test_identical_keyframes_give_a_constant_reference(robot):
    theta = np.tile(robot.joints.home + np.radians(3.0), (4, 1))
    theta[:, robot.joints.index("head_yaw")] = 0.2
    support = ("left_foot", "right_foot", "left_foot")
    motion = Motion(robot.name, robot.joints.names, theta, [0.2, 0.3, 0.4], support)
    ref = kinematic_reference(robot, motion, reference_grid(motion, 0.01))
    np.testing.assert_allclose(
        ref.Ts_world_segment, ref.Ts_world_segment[:1].repeat(91, 0), atol=1e-12
    )
    np.testing.assert_array_equal(ref.q, np.broadcast_to(theta[0], ref.q.shape))


@pytest.mark.parametrize("order", [LINEAR, CUBIC])
def test_unyielding_segment_keeps_its_world_pose_within_each_phase(robot, order):
    motion = walking_motion(robot, order)
    times = reference_grid(motion, 0.005)
    ref = kinematic_reference(robot, motion, times)
    T_support = ref.Ts_world_segment[np.arange(len(times)), ref.support_index]  # (N, 4, 4)
    moved = 0.0
    for k in range(motion.n_phases):
        inside = (times >= motion.times[k]) & (times < motion.times[k + 1])
        if k == motion.n_phases - 1:
            inside |= times == motion.times[-1]
        assert np.all(ref.support_index[inside] == robot.segment_index(motion.support[k]))
        np.testing.assert_allclose(
            T_support[inside], T_support[inside][:1].repeat(inside.sum(), 0), atol=1e-9, rtol=0
        )
        swing = robot.segment_index(
            "right_foot" if motion.support[k] == "left_foot" else "left_foot"
        )
        p = ref.Ts_world_segment[inside, swing, :3, 3]
        moved = max(moved, float(np.max(np.linalg.norm(p - p[0], axis=-1))))
    assert moved > 0.005  # the other foot really moves: the test is not about a still robot


def test_reference_is_continuous_across_phase_changes(robot):
    motion = walking_motion(robot)
    eps = 1e-7
    t_switch = motion.times[1:-1]
    before = kinematic_reference(robot, motion, t_switch - eps).Ts_world_segment
    at = kinematic_reference(robot, motion, t_switch).Ts_world_segment
    after = kinematic_reference(robot, motion, t_switch + eps).Ts_world_segment
    # Segment speeds are below 1 m/s (and rotation rates a few rad/s): a continuous Γ moves
    # at most a few eps either side of a switch; a re-anchoring error would jump by millimetres.
    assert np.max(np.abs(at - before)) < 1e-6
    assert np.max(np.abs(after - at)) < 1e-6
    ref = kinematic_reference(robot, motion, reference_grid(motion, 0.001))
    step = np.max(np.abs(np.diff(ref.Ts_world_segment[..., :3, 3], axis=0)))
    assert step < 1e-3  # below 1 mm per ms everywhere on the grid


def test_new_support_is_frozen_where_the_chain_put_it(robot):
    motion = walking_motion(robot)
    t1 = motion.times[1]
    right = robot.segment_index("right_foot")
    at_switch = kinematic_reference(robot, motion, np.array([t1 - 1e-12])).Ts_world_segment[0]
    later = kinematic_reference(robot, motion, np.array([t1 + 0.1])).Ts_world_segment[0]
    np.testing.assert_allclose(later[right], at_switch[right], atol=1e-9)


def test_first_phase_support_sole_starts_level_on_the_floor(robot):
    motion = walking_motion(robot)
    ref = kinematic_reference(robot, motion, np.array([0.0]))
    soles = sole_poses(robot, ref.Ts_world_segment[0])
    np.testing.assert_allclose(soles["left_sole"][:3, :3], np.eye(3), atol=1e-12)
    assert abs(soles["left_sole"][2, 3]) < 1e-12
    mid = 0.5 * (soles["left_sole"][:2, 3] + soles["right_sole"][:2, 3])
    np.testing.assert_allclose(mid, 0.0, atol=1e-12)


def test_a_given_start_pose_moves_the_whole_reference_rigidly(robot):
    motion = walking_motion(robot)
    times = reference_grid(motion, 0.05)
    G = np.eye(4)
    G[:3, :3] = exp_so3(np.array([0.1, -0.2, 0.7]))
    G[:3, 3] = [0.3, -0.1, 0.05]
    T0 = initial_trunk_pose(robot, motion.theta[0], motion.support[0])
    ref = kinematic_reference(robot, motion, times)
    moved = kinematic_reference(robot, motion, times, T_world_trunk0=G @ T0)
    np.testing.assert_allclose(moved.Ts_world_segment, G @ ref.Ts_world_segment, atol=1e-12)


def test_times_in_any_order_give_the_same_samples(robot):
    motion = walking_motion(robot)
    times = reference_grid(motion, 0.02)
    perm = np.random.default_rng(0).permutation(len(times))
    ref = kinematic_reference(robot, motion, times)
    shuffled = kinematic_reference(robot, motion, times[perm])
    np.testing.assert_allclose(shuffled.Ts_world_segment, ref.Ts_world_segment[perm], atol=1e-14)


def test_reference_holds_the_last_pose_after_the_motion(robot):
    motion = walking_motion(robot)
    T = motion.duration
    ref = kinematic_reference(robot, motion, np.array([T, T + 0.5, T + 3.0]))
    np.testing.assert_allclose(
        ref.Ts_world_segment[1:], ref.Ts_world_segment[:1].repeat(2, 0), atol=1e-12
    )


def test_reference_grid_runs_from_zero_to_the_duration_in_steps_of_dt():
    robot_names = ("a", "b")
    motion = Motion("khr1", robot_names, np.zeros((3, 2)), [0.3, 0.45], ("x", "y"))
    grid = reference_grid(motion, 0.05)
    assert grid[0] == 0.0 and grid[-1] == motion.duration
    np.testing.assert_allclose(np.diff(grid), 0.05, atol=1e-12)
    odd = reference_grid(motion, 0.2)
    np.testing.assert_allclose(odd, [0.0, 0.2, 0.4, 0.6, 0.75])
    with pytest.raises(MotionError, match="dt"):
        reference_grid(motion, 0.0)


def test_bad_inputs_are_refused_with_a_clear_error(robot):
    motion = walking_motion(robot)
    with pytest.raises(MotionError, match="finite"):
        kinematic_reference(robot, motion, np.array([0.0, np.nan]))
    other = load_robot("khr1" if robot.name == "khr1-21" else "khr1-21")
    with pytest.raises(MotionError, match="joints"):
        kinematic_reference(other, motion, np.array([0.0]))
    odd = dataclasses.replace(motion, support=("left_foot", "tail", *motion.support[2:]))
    with pytest.raises(MotionError, match="keyframe 2: unknown support segment 'tail'"):
        kinematic_reference(robot, odd, np.array([0.0]))
    with pytest.raises(MotionError, match="T_world_trunk0"):
        kinematic_reference(robot, motion, np.array([0.0]), T_world_trunk0=np.eye(3))
