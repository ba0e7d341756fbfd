"""The paper's forward step: 9 keyframes within limits, home → home, both feet one step ahead."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import MotionError
from engine.gaits import PHASES, forward_step
from engine.gaits.step import sole_margin
from engine.kinematics.placement import sole_poses
from engine.kinematics.reference import kinematic_reference
from engine.robot import load_robot

CASES = [("khr1-21", "left"), ("khr1-21", "right"), ("khr1", "left"), ("khr1", "right")]


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("khr1-21", "khr1")}


@pytest.fixture(scope="module")
def steps(robots):
    return {(r, f): forward_step(robots[r], 0.03, f) for r, f in CASES}


@pytest.mark.parametrize("case", CASES)
def test_nine_keyframes_within_limits_home_to_home(robots, steps, case):
    robot, motion = robots[case[0]], steps[case]
    assert motion.theta.shape == (9, robot.n_joints) and motion.n_phases == 8 == len(PHASES)
    assert motion.joints == robot.joints.names and motion.robot == robot.name
    assert np.all(motion.theta >= robot.joints.lower) and np.all(motion.theta <= robot.joints.upper)
    np.testing.assert_array_equal(motion.theta[0], motion.theta[-1])
    np.testing.assert_array_equal(motion.theta[0], robot.joints.home)
    assert np.all(motion.tau >= 0.3) and np.all(motion.tau <= 0.8)  # slow enough for 1.2 kg
    assert len({tuple(row) for row in motion.theta}) == 8  # every inner keyframe is a new pose


@pytest.mark.parametrize("case", CASES)
def test_support_sequence_trailing_then_leading(steps, case):
    lead = f"{case[1]}_foot"
    trail = "right_foot" if lead == "left_foot" else "left_foot"
    assert steps[case].support == (trail,) * 4 + (lead,) * 4


@pytest.mark.parametrize("case", CASES)
def test_played_kinematically_both_feet_end_one_step_ahead(robots, steps, case):
    robot, motion = robots[case[0]], steps[case]
    ref = kinematic_reference(robot, motion, motion.times)
    soles = sole_poses(robot, ref.Ts_world_segment)  # name → (9, 4, 4)
    for name, T in soles.items():
        start, end = T[0], T[-1]
        assert end[0, 3] - start[0, 3] == pytest.approx(0.030, abs=5e-4), name
        assert end[1, 3] == pytest.approx(start[1, 3], abs=5e-4), name
        assert end[2, 3] == pytest.approx(start[2, 3], abs=5e-4), name
        np.testing.assert_allclose(end[:3, :3], start[:3, :3], atol=1e-6)  # no turn


@pytest.mark.parametrize("case", CASES[:2])
def test_feet_follow_the_plan_at_every_keyframe(robots, steps, case):
    robot, motion = robots[case[0]], steps[case]
    lead = f"{case[1]}_sole"
    trail = "right_sole" if case[1] == "left" else "left_sole"
    soles = sole_poses(robot, kinematic_reference(robot, motion, motion.times).Ts_world_segment)
    dl, dt = soles[lead][:, :3, 3] - soles[lead][0, :3, 3], soles[trail][:, :3, 3]
    dt = dt - dt[0]
    lift = motion.meta["lift_m"]
    np.testing.assert_allclose(dl[:, 0], [0, 0, 0, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03], atol=1e-6)
    np.testing.assert_allclose(dl[:, 2], [0, 0, lift, lift, 0, 0, 0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(dt[:, 0], [0, 0, 0, 0, 0, 0, 0.03, 0.03, 0.03], atol=1e-6)
    np.testing.assert_allclose(dt[:, 2], [0, 0, 0, 0, 0, 0, lift, 0, 0], atol=1e-6)


@pytest.mark.parametrize("case", CASES[:2])
def test_centre_of_mass_over_the_support_foot_while_one_foot_is_up(robots, steps, case):
    robot, motion = robots[case[0]], steps[case]
    ref = kinematic_reference(robot, motion, motion.times)
    masses = np.array([s.mass for s in robot.description.segments])
    coms = np.array([s.com for s in robot.description.segments])
    for k in (2, 3, 6):
        Ts = ref.Ts_world_segment[k]
        com = (masses[:, None] * ((Ts[:, :3, :3] @ coms[:, :, None])[..., 0] + Ts[:, :3, 3])).sum(
            0
        ) / masses.sum()
        support = motion.support[k - 1]
        T_foot = Ts[robot.segment_index(support)]
        assert sole_margin(robot, T_foot, support, com) > 0.005, (k, support)


def test_impossible_settings_are_refused(robots):
    robot = robots["khr1-21"]
    with pytest.raises(MotionError, match="length"):
        forward_step(robot, -0.01)
    with pytest.raises(MotionError, match="left' or 'right"):
        forward_step(robot, 0.03, "middle")
    with pytest.raises(MotionError, match="durations"):
        forward_step(robot, 0.03, durations=(0.5,) * 7)
    with pytest.raises(MotionError, match="> 0 s"):
        forward_step(robot, 0.03, durations=(0.5,) * 7 + (0.0,))
    with pytest.raises(MotionError, match="lift"):
        forward_step(robot, 0.03, lift=float("nan"))
    with pytest.raises(MotionError, match="IK cannot reach keyframe 3"):
        forward_step(robot, 0.20)


@pytest.mark.parametrize("length", [0.025, 0.04, 0.05])
def test_the_papers_other_step_lengths_end_that_far_ahead(robots, length):
    robot = robots["khr1-21"]
    motion = forward_step(robot, length, "right")
    ref = kinematic_reference(robot, motion, motion.times[[0, -1]])
    for name, T in sole_poses(robot, ref.Ts_world_segment).items():
        assert T[1, 0, 3] - T[0, 0, 3] == pytest.approx(length, abs=5e-4), name
        assert T[1, 1, 3] == pytest.approx(T[0, 1, 3], abs=5e-4), name
