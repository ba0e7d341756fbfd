"""Pure motion edits: list edits keep timing consistent, mirror is a true reflection."""

from __future__ import annotations

import numpy as np
import pytest

from engine import motion_edit as edit
from engine.errors import ModelError, MotionError
from engine.motion import Motion, interpolate
from engine.robot import load_robot

M = np.diag([1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def mirror_map(robot):
    return edit.MirrorMap.from_robot(robot)


def _motion(robot, K=3, seed=0) -> Motion:
    rng = np.random.default_rng(seed)
    lo, hi = robot.joints.lower, robot.joints.upper
    theta = lo + (hi - lo) * rng.uniform(0.2, 0.8, size=(K + 1, robot.n_joints))
    sup = tuple(("left_foot", "right_foot")[i % 2] for i in range(K))
    return Motion(robot.name, robot.joints.names, theta, 0.3 + 0.1 * np.arange(K), sup)


def test_insert_after_inner_keyframe_keeps_the_path_and_timing(robot):
    m = _motion(robot)
    out = edit.insert_after(m, 1)
    assert out.n_phases == m.n_phases + 1
    assert out.duration == pytest.approx(m.duration)
    t = np.linspace(0, m.duration, 37)
    np.testing.assert_allclose(interpolate(out, t), interpolate(m, t), atol=1e-12)
    assert out.support == (m.support[0], m.support[1], m.support[1], m.support[2])
    assert m.n_phases == 3  # the argument is untouched


def test_insert_after_last_appends_a_copy(robot):
    m = _motion(robot)
    out = edit.insert_after(m, 3)
    np.testing.assert_array_equal(out.theta[4], m.theta[3])
    assert out.tau[-1] == m.tau[-1] and out.support[-1] == m.support[-1]


def test_duplicate_holds_the_pose_and_shifts_later_keys(robot):
    m = _motion(robot)
    out = edit.duplicate(m, 1)
    np.testing.assert_array_equal(out.theta[2], m.theta[1])
    np.testing.assert_array_equal(out.theta[3:], m.theta[2:])
    assert out.times[3] == pytest.approx(m.times[2] + m.tau[1])


def test_delete_inner_keyframe_merges_its_phases(robot):
    m = _motion(robot)
    out = edit.delete(m, 2)
    np.testing.assert_array_equal(out.theta, np.delete(m.theta, 2, axis=0))
    np.testing.assert_allclose(out.tau, [m.tau[0], m.tau[1] + m.tau[2]])
    assert out.support == (m.support[0], m.support[1])
    assert edit.delete(m, 0).n_phases == 2 and edit.delete(m, 3).n_phases == 2


def test_delete_refuses_to_leave_a_single_keyframe(robot):
    m = edit.delete(edit.delete(_motion(robot), 0), 0)
    with pytest.raises(MotionError, match="at least two"):
        edit.delete(m, 0)


def test_move_reorders_rows_only(robot):
    m = _motion(robot)
    out = edit.move(m, 0, 2)
    np.testing.assert_array_equal(out.theta[[0, 1, 2, 3]], m.theta[[1, 2, 0, 3]])
    np.testing.assert_array_equal(out.tau, m.tau)
    assert edit.move(out, 2, 0).theta.tolist() == m.theta.tolist()


def test_set_tau_and_support_validate(robot):
    m = _motion(robot)
    assert edit.set_tau(m, 1, 0.8).tau[1] == 0.8
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(MotionError, match="τ"):
            edit.set_tau(m, 1, bad)
    with pytest.raises(MotionError, match="phase 3"):
        edit.set_tau(m, 3, 0.5)
    with pytest.raises(MotionError, match="unknown support"):
        edit.set_support(m, 0, "left_hand", robot.segment_names)
    assert edit.set_support(m, 0, "right_foot", robot.segment_names).support[0] == "right_foot"


def test_set_angles_checks_names_finiteness_and_limits(robot):
    m = _motion(robot)
    limits = (robot.joints.lower, robot.joints.upper)
    out = edit.set_angles(m, 1, {"left_knee": -0.5}, limits)
    assert out.theta[1, robot.joints.index("left_knee")] == -0.5
    with pytest.raises(MotionError, match="unknown joint"):
        edit.set_angles(m, 1, {"left_toe": 0.0})
    with pytest.raises(MotionError, match="finite"):
        edit.set_angles(m, 1, {"left_knee": float("nan")})
    with pytest.raises(MotionError, match="left_knee"):
        edit.set_angles(m, 1, {"left_knee": 0.5}, limits)  # the left knee bends negative


def test_mirror_signs_follow_the_axes(robot, mirror_map):
    sign = dict(zip(robot.joints.names, mirror_map.sign, strict=True))
    assert sign["left_shoulder_pitch"] == -1  # axes (0,−1,0) / (0,1,0): a_R = M a_L
    assert sign["left_shoulder_roll"] == 1  # axes (1,0,0) / (−1,0,0): a_R = −M a_L
    assert sign["left_hip_roll"] == -1 and sign["left_knee"] == -1 and sign["head_yaw"] == -1


def test_mirror_map_rejects_axes_that_are_not_mirror_images():
    with pytest.raises(ModelError, match="not mirror images"):
        edit.MirrorMap.from_axes(["left_a", "right_a"], np.array([[1.0, 0, 0], [0, 0, 1.0]]))
    with pytest.raises(ModelError, match="no mirror partner"):
        edit.MirrorMap.from_axes(["left_a"], np.array([[1.0, 0, 0]]))


def test_mirror_left_to_right_gives_a_reflected_body(robot, mirror_map):
    m = _motion(robot)
    q = m.theta[1].copy()
    q[robot.joints.index("head_yaw")] = 0.0  # the mid-plane joint must be symmetric itself
    m = edit.set_pose(m, 1, q)
    out = edit.mirror(m, 1, mirror_map, "left_to_right")
    Ts = robot.segment_poses(out.theta[1])  # trunk at the origin, on the mirror plane
    names = robot.segment_names
    for i, name in enumerate(names):
        if name.startswith("left_"):
            r = names.index("right_" + name[5:])
            np.testing.assert_allclose(Ts[r, :3, 3], M @ Ts[i, :3, 3], atol=1e-12)
            np.testing.assert_allclose(Ts[r, :3, :3], M @ Ts[i, :3, :3] @ M, atol=1e-12)
    left = [j for j, s in enumerate(mirror_map.side) if s == "left"]
    np.testing.assert_array_equal(out.theta[1, left], m.theta[1, left])


def test_mirror_swap_twice_is_identity_and_stays_in_limits(robot, mirror_map):
    m = _motion(robot, K=2, seed=3)
    twice = edit.mirror(edit.mirror(m, 2, mirror_map, "swap"), 2, mirror_map, "swap")
    np.testing.assert_array_equal(twice.theta, m.theta)
    once = edit.mirror(m, 2, mirror_map, "swap").theta[2]
    assert np.all(once >= robot.joints.lower - 1e-12) and np.all(once <= robot.joints.upper + 1e-12)


def test_mirror_motion_swaps_supports(robot, mirror_map):
    m = _motion(robot)
    out = edit.mirror_motion(m, mirror_map)
    assert out.support == ("right_foot", "left_foot", "right_foot")
    np.testing.assert_array_equal(edit.mirror_motion(out, mirror_map).theta, m.theta)


def test_reset_to_home(robot):
    out = edit.reset_to_home(_motion(robot), 2, robot.joints.home)
    np.testing.assert_array_equal(out.theta[2], robot.joints.home)
