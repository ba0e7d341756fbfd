"""CoM over support, guaranteed: a long IK drag stops where the centre of mass is still over the
support sole (real placo; checked with the engine's own FK and mass table), and says so; a short
drag is not touched."""

from __future__ import annotations

import numpy as np
import pytest

from engine.ik import PoseSolver
from engine.ik.balance import inside, sole_polygon
from engine.kinematics import com_world
from engine.robot import load_robot


@pytest.fixture(scope="module")
def setup():
    robot = load_robot("khr1-21")
    qpos = robot.home_qpos()
    T = np.eye(4)
    T[:3, 3] = qpos[:3]
    return robot, PoseSolver(robot), qpos[7:].copy(), T


@pytest.mark.parametrize("shift_m", [(0.15, 0.0, 0.05), (0.0, 0.15, 0.02)])
def test_a_long_drag_stops_with_the_com_over_the_support_sole(setup, shift_m):
    robot, solver, q, T = setup
    il, ir = robot.segment_index("left_foot"), robot.segment_index("right_foot")
    before = robot.segment_poses(q, T)
    target = before[il].copy()
    target[:3, 3] += shift_m
    res = solver.solve(q, T, "right_foot", {"left_foot": target}, com=True)
    Ts = robot.segment_poses(res.q, res.T_world_trunk)
    assert inside(sole_polygon(robot, "right_foot", Ts[ir]), com_world(robot, Ts)[:2])
    assert not res.reached and "CoM over support: stopped at" in res.message
    np.testing.assert_allclose(Ts[ir], before[ir], atol=1e-3)  # the support foot is held
    moved = np.dot(Ts[il, :3, 3] - before[il, :3, 3], np.asarray(shift_m))
    assert moved > 0.05 * np.dot(shift_m, shift_m)  # it went part of the way, not frozen


def test_a_short_drag_is_not_held_back(setup):
    robot, solver, q, T = setup
    target = robot.segment_poses(q, T)[robot.segment_index("left_foot")].copy()
    target[0, 3] += 0.02
    res = solver.solve(q, T, "right_foot", {"left_foot": target}, com=True)
    assert res.reached and res.message == ""
