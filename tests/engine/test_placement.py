"""The initial trunk pose: keyframe 0 standing with its support sole level at z = 0."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import MotionError
from engine.kinematics import initial_qpos, initial_trunk_pose, sole_frame_of, sole_poses, yaw_of
from engine.robot import load_robot


@pytest.fixture(scope="module", params=["khr1-21", "khr1"])
def robot(request):
    return load_robot(request.param)


def soles_at(robot, q, support):
    T_world_trunk = initial_trunk_pose(robot, q, support)
    return T_world_trunk, sole_poses(robot, robot.segment_poses(q, T_world_trunk))


def test_home_pose_stands_on_both_soles_at_the_mujoco_home_height(robot):
    T_world_trunk, soles = soles_at(robot, robot.joints.home, "left_foot")
    for T in soles.values():
        np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)
        assert abs(T[2, 3]) < 1e-12
    np.testing.assert_allclose(
        soles["left_sole"][:2, 3] + soles["right_sole"][:2, 3], 0, atol=1e-12
    )
    home = robot.home_qpos()
    assert T_world_trunk[2, 3] == pytest.approx(home[2], abs=1e-6)
    np.testing.assert_allclose(T_world_trunk[:3, :3], np.eye(3), atol=1e-12)


def test_support_sole_is_level_with_yaw_zero_in_a_leaning_pose(robot):
    q = robot.joints.home.copy()
    for joint, deg in (("left_hip_roll", 8.0), ("left_ankle_pitch", -10.0), ("right_knee", 30.0)):
        q[robot.joints.index(joint)] += np.radians(deg)
    if "left_hip_yaw" in robot.joints.names:
        q[robot.joints.index("left_hip_yaw")] = np.radians(15.0)
    T_world_trunk, soles = soles_at(robot, q, "left_foot")
    np.testing.assert_allclose(soles["left_sole"][:3, :3], np.eye(3), atol=1e-12)
    assert abs(soles["left_sole"][2, 3]) < 1e-12
    mid = 0.5 * (soles["left_sole"][:2, 3] + soles["right_sole"][:2, 3])
    np.testing.assert_allclose(mid, 0.0, atol=1e-12)
    _, right = soles_at(robot, q, "right_sole")
    np.testing.assert_allclose(right["right_sole"][:3, :3], np.eye(3), atol=1e-12)
    assert abs(right["right_sole"][2, 3]) < 1e-12


def test_hip_yaw_turns_the_trunk_not_the_support_foot():
    robot = load_robot("khr1-21")
    q = robot.joints.home.copy()
    q[robot.joints.index("left_hip_yaw")] = np.radians(15.0)
    T_world_trunk, soles = soles_at(robot, q, "left_foot")
    assert np.degrees(yaw_of(soles["left_sole"][:3, :3])) == pytest.approx(0.0, abs=1e-9)
    assert abs(np.degrees(yaw_of(T_world_trunk[:3, :3]))) == pytest.approx(15.0, abs=1e-9)


def test_support_is_named_by_segment_or_by_sole_frame(robot):
    assert sole_frame_of(robot, "right_foot") == "right_sole"
    assert sole_frame_of(robot, "left_sole") == "left_sole"
    a = initial_trunk_pose(robot, robot.joints.home, "right_foot")
    b = initial_trunk_pose(robot, robot.joints.home, "right_sole")
    np.testing.assert_array_equal(a, b)


def test_bad_support_or_angles_are_refused(robot):
    with pytest.raises(MotionError, match="'left_forearm' has no sole frame"):
        initial_trunk_pose(robot, robot.joints.home, "left_forearm")
    q = robot.joints.home.copy()
    q[3] = np.nan
    with pytest.raises(MotionError, match="non-finite"):
        initial_trunk_pose(robot, q, "left_foot")
    with pytest.raises(MotionError, match="q0 must be"):
        initial_trunk_pose(robot, q[:-1], "left_foot")


def test_initial_qpos_puts_mujoco_in_the_same_pose(robot):
    q = robot.joints.home.copy()
    q[robot.joints.index("left_hip_roll")] += np.radians(6.0)
    q[robot.joints.index("right_ankle_roll")] -= np.radians(6.0)
    q[robot.joints.index("left_shoulder_pitch")] += np.radians(30.0)
    qpos = initial_qpos(robot, q, "right_foot")
    assert qpos.shape == (7 + robot.n_joints,)
    assert qpos[3] >= 0 and np.linalg.norm(qpos[3:7]) == pytest.approx(1.0, abs=1e-12)
    expected = robot.segment_poses(q, initial_trunk_pose(robot, q, "right_foot"))
    np.testing.assert_allclose(robot.fk_mujoco(qpos), expected, atol=1e-9)
