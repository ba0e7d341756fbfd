"""Keyframe world poses: the incremental keyframe poser agrees with the kinematic reference."""

from __future__ import annotations

import numpy as np
import pytest

from engine import motion_edit as edit
from engine.gaits.step import forward_step
from engine.kinematics import KeyframePoser, com_world, kinematic_reference
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def _reference(robot, motion) -> np.ndarray:
    return kinematic_reference(robot, motion, motion.times).Ts_world_segment


def test_keyframe_poser_matches_the_kinematic_reference_through_successive_edits(robot):
    poser = KeyframePoser(robot)
    m = forward_step(robot, 0.03, "left")
    np.testing.assert_allclose(poser.poses(m), _reference(robot, m), atol=1e-9)
    knee = robot.joints.index("left_knee")
    for k in (2, 0, m.n_phases):  # a middle key, the start pose (moves the trunk), the last key
        q = np.array(m.theta[k])
        q[knee] += 0.1
        m = edit.set_pose(m, k, q)
        np.testing.assert_allclose(poser.poses(m), _reference(robot, m), atol=1e-9)
    m = edit.set_support(m, 0, "right_foot", robot.segment_names)
    np.testing.assert_allclose(poser.poses(m), _reference(robot, m), atol=1e-9)
    m = edit.insert_after(m, 1)  # K changes: everything recomputed
    np.testing.assert_allclose(poser.poses(m), _reference(robot, m), atol=1e-9)


def test_an_edit_of_one_keyframe_moves_only_it_and_the_later_ones(robot):
    poser = KeyframePoser(robot)
    m = forward_step(robot, 0.03, "left")
    before = poser.poses(m)
    q = np.array(m.theta[2])
    q[robot.joints.index("right_knee")] += 0.2
    after = poser.poses(edit.set_pose(m, 2, q))
    np.testing.assert_array_equal(after[:2], before[:2])
    assert np.abs(after[2:] - before[2:]).max() > 1e-3


def test_com_is_the_mass_weighted_mean_and_follows_the_robot(robot):
    m = forward_step(robot, 0.03, "left")
    Ts = _reference(robot, m)[0]
    c = com_world(robot, Ts)
    assert c.shape == (3,) and 0.05 < c[2] < 0.4  # above the feet, below the head [m]
    shifted = Ts.copy()
    shifted[:, :3, 3] += [0.1, -0.2, 0.05]
    np.testing.assert_allclose(com_world(robot, shifted), c + [0.1, -0.2, 0.05], atol=1e-12)
