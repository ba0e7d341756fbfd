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
    """The robot on its right foot: the home pose with the left foot lifted 2 cm (com=True), so
    the centre of mass starts over the right sole (standing on both feet it is between them)."""
    robot = load_robot("khr1-21")
    solver = PoseSolver(robot)
    qpos = robot.home_qpos()
    T = np.eye(4)
    T[:3, 3] = qpos[:3]
    il, ir = robot.segment_index("left_foot"), robot.segment_index("right_foot")
    lifted = robot.segment_poses(qpos[7:], T)[il].copy()
    lifted[:3, 3] += (0.0, 0.0, 0.02)
    start = solver.solve(qpos[7:], T, "right_foot", {"left_foot": lifted}, com=True)
    Ts = robot.segment_poses(start.q, start.T_world_trunk)
    assert start.reached and inside(
        sole_polygon(robot, "right_foot", Ts[ir]), com_world(robot, Ts)[:2]
    )
    return robot, solver, start.q.copy(), start.T_world_trunk.copy()


@pytest.mark.parametrize("shift_m", [(0.2, 0.0, 0.03), (0.0, 0.15, 0.0)])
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


@pytest.mark.parametrize("name", ["khr1", "khr1-21"])
def test_the_sole_polygon_is_the_collision_box_under_each_foot_standing_on_the_floor(name):
    import mujoco  # noqa: PLC0415 - only this test reads the MuJoCo model itself

    robot = load_robot(name)
    qpos = robot.home_qpos()
    T = np.eye(4)
    T[:3, 3] = qpos[:3]
    Ts = robot.segment_poses(qpos[7:], T)
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    for foot in ("left_foot", "right_foot"):
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, foot)
        g = next(i for i in range(m.ngeom) if m.geom_bodyid[i] == body and m.geom_contype[i])
        corners = [(sx, sy, -1.0) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        R = d.geom_xmat[g].reshape(3, 3)
        world = d.geom_xpos[g] + (np.array(corners) * m.geom_size[g]) @ R.T
        polygon = sole_polygon(robot, foot, Ts[robot.segment_index(foot)])
        np.testing.assert_allclose(polygon, world[:, :2], atol=1e-9)  # the box MuJoCo collides
        np.testing.assert_allclose(world[:, 2], 0.0, atol=2e-3)  # standing: the sole on the floor
