"""PoseSolver: support held, targets met, unreachable targets stop short, limits respected."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from engine.errors import ModelError
from engine.ik import IKResult, PoseSolver
from engine.robot import load_robot


@pytest.fixture(scope="module", params=["khr1-21", "khr1"])
def setup(request):
    robot = load_robot(request.param)
    qpos = robot.home_qpos()
    T = np.eye(4)
    T[:3, 3] = qpos[:3]
    return robot, PoseSolver(robot), qpos[7:].copy(), T


def _poses(robot, res: IKResult) -> dict[str, np.ndarray]:
    Ts = robot.segment_poses(res.q, res.T_world_trunk)  # the engine's own FK, not placo's
    return {n: Ts[i] for i, n in enumerate(robot.segment_names)}


def _within_limits(robot, q: np.ndarray) -> bool:
    return bool(np.all(q >= robot.joints.lower) and np.all(q <= robot.joints.upper))


def test_dragging_left_foot_2cm_forward_keeps_right_foot(setup):
    robot, solver, q, T = setup
    before = {n: T_ for n, T_ in zip(robot.segment_names, robot.segment_poses(q, T), strict=True)}
    target = before["left_foot"].copy()
    target[0, 3] += 0.02
    res = solver.solve(q, T, "right_foot", {"left_foot": target})
    after = _poses(robot, res)
    assert res.reached and res.message == ""
    assert np.linalg.norm(after["left_foot"][:3, 3] - target[:3, 3]) < 1e-3
    assert np.abs(after["left_foot"][:3, :3] - target[:3, :3]).max() < 1e-3
    assert np.linalg.norm(after["right_foot"][:3, 3] - before["right_foot"][:3, 3]) < 1e-3
    assert np.abs(after["right_foot"][:3, :3] - before["right_foot"][:3, :3]).max() < 1e-6
    assert _within_limits(robot, res.q)


def test_arms_and_head_stay_when_a_foot_is_dragged(setup):
    robot, solver, q, T = setup
    target = robot.segment_poses(q, T)[robot.segment_index("left_foot")].copy()
    target[:3, 3] += (0.01, 0.01, 0.01)
    res = solver.solve(q, T, "right_foot", {"left_foot": target})
    legs = [
        i for i, n in enumerate(robot.joints.names) if "hip" in n or "knee" in n or "ankle" in n
    ]
    others = np.setdiff1d(np.arange(robot.n_joints), legs)
    np.testing.assert_array_equal(res.q[others], q[others])


def test_unreachable_target_stops_short_without_exception(setup):
    robot, solver, q, T = setup
    before = robot.segment_poses(q, T)
    target = before[robot.segment_index("left_foot")].copy()
    target[0, 3] += 0.30  # far beyond the leg's reach
    res = solver.solve(q, T, "right_foot", {"left_foot": target}, iterations=20)
    assert not res.reached
    assert "left_foot" in res.message and "unreachable" in res.message
    assert _within_limits(robot, res.q)
    pos_err, _ = res.errors["left_foot"]
    assert 0.05 < pos_err < 0.30  # moved towards it, stopped short
    right = _poses(robot, res)["right_foot"]
    assert np.linalg.norm(right[:3, 3] - before[robot.segment_index("right_foot"), :3, 3]) < 1e-3


def test_lifting_a_foot_moves_the_centre_of_mass_over_the_support(setup):
    robot, solver, q, T = setup
    before = robot.segment_poses(q, T)
    target = before[robot.segment_index("left_foot")].copy()
    target[2, 3] += 0.02
    res = solver.solve(q, T, "right_foot", {"left_foot": target}, iterations=20)
    assert res.reached
    seg, p = robot.sole_frames["right_sole"]
    sole = (_poses(robot, res)[seg] @ np.append(p, 1.0))[:3]
    assert np.linalg.norm(res.com[:2] - sole[:2]) < 0.01  # within 1 cm of the sole centre
    assert abs(res.com[1] - sole[1]) < abs(T[1, 3] - sole[1])  # moved towards the right foot


def test_sole_frame_target_and_trunk_upright(setup):
    robot, solver, q, T = setup
    seg, p = robot.sole_frames["left_sole"]
    T_world_sole = robot.segment_poses(q, T)[robot.segment_index(seg)].copy()
    T_world_sole[:3, 3] = (T_world_sole @ np.append(p, 1.0))[:3] + (0.015, 0.0, 0.01)
    res = solver.solve(q, T, "right_foot", {"left_sole": T_world_sole})
    assert res.reached, res.message
    assert res.errors["left_sole"][0] < 1e-6
    assert abs(res.T_world_trunk[2, 2] - 1.0) < 1e-3  # trunk z axis still (nearly) vertical


def test_free_support_holds_the_trunk_and_moves_a_hand(setup):
    robot, solver, q, T = setup
    i = robot.segment_index("left_forearm")
    q_goal = q.copy()
    q_goal[robot.joints.index("left_shoulder_pitch")] += 0.6
    q_goal[robot.joints.index("left_shoulder_roll")] += 0.3
    target = robot.segment_poses(q_goal, T)[i]  # reachable by construction
    res = solver.solve(q, T, None, {"left_forearm": target}, position_only=["left_forearm"])
    np.testing.assert_allclose(res.T_world_trunk, T, atol=1e-12)
    assert res.reached, res.message
    assert res.errors["left_forearm"][0] < 5e-4
    assert _within_limits(robot, res.q)


def test_out_of_limit_start_is_clipped_and_said(setup):
    robot, solver, q, T = setup
    bad = q.copy()
    bad[0] = robot.joints.upper[0] + 0.5
    res = solver.solve(bad, T, "right_foot", {})
    assert "clipped" in res.message and robot.joints.names[0] in res.message
    assert _within_limits(robot, res.q)


def test_bad_inputs_raise_clear_errors(setup):
    robot, solver, q, T = setup
    with pytest.raises(ModelError, match="left_toe"):
        solver.solve(q, T, "right_foot", {"left_toe": np.eye(4)})
    with pytest.raises(ValueError, match="q must be"):
        solver.solve(q[:-1], T, "right_foot", {})
    with pytest.raises(ValueError, match="q must be"):
        solver.solve(np.full_like(q, np.nan), T, "right_foot", {})
    with pytest.raises(ValueError, match="rotation"):
        solver.solve(q, T, "right_foot", {"left_foot": np.diag([2.0, 1.0, 1.0, 1.0])})


def test_dragging_the_torso_down_bends_the_support_leg(setup):
    robot, solver, q, T = setup
    target = T.copy()
    target[2, 3] -= 0.01
    target[1, 3] -= 0.005
    res = solver.solve(q, T, "right_foot", {"trunk": target})
    assert res.reached, res.message
    # khr1 (5-DoF legs): a hard trunk task is over-determined, so the soft residual stays
    assert res.errors["trunk"][0] < 5e-4 and res.errors["trunk"][1] < 1e-3
    i = robot.segment_index("right_foot")
    before, after = robot.segment_poses(q, T)[i], _poses(robot, res)["right_foot"]
    assert np.linalg.norm(after[:3, 3] - before[:3, 3]) < 1e-6


def test_concurrent_calls_give_the_serial_answers(setup):
    robot, solver, q, T = setup
    i = robot.segment_index("left_foot")
    targets = []
    for dx in np.linspace(-0.02, 0.02, 8):
        target = robot.segment_poses(q, T)[i].copy()
        target[0, 3] += dx
        targets.append(target)
    serial = [solver.solve(q, T, "right_foot", {"left_foot": t}).q for t in targets]
    with ThreadPoolExecutor(4) as pool:
        futures = [pool.submit(solver.solve, q, T, "right_foot", {"left_foot": t}) for t in targets]
        parallel = [f.result().q for f in futures]
    np.testing.assert_array_equal(np.array(parallel), np.array(serial))


def test_a_drag_reusing_its_qp_matches_fresh_solves(setup):
    """Interactive solves re-aim the QP of their shape (engine/ik/tasks.py): over a drag out and
    back (one unreachable event among them) every pose is a fresh QP's to 1e-9 rad."""
    robot, _, q, T = setup
    reused, fresh = PoseSolver(robot), PoseSolver(robot)
    start = robot.segment_poses(q, T)[robot.segment_index("left_foot")]
    qa, Ta, qb, Tb = q, T, q, T
    for i in range(30):
        target = start.copy()
        target[0, 3] += 0.001 * (i % 15)
        target[1, 3] += 0.2 if i == 20 else 0.0  # out of reach: stops short
        a = reused.solve(qa, Ta, "right_foot", {"left_foot": target}, interactive=True)
        fresh._qps.clear()
        b = fresh.solve(qb, Tb, "right_foot", {"left_foot": target}, interactive=True)
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9, err_msg=f"event {i}")
        assert a.reached == b.reached == (i != 20)
        qa, Ta, qb, Tb = a.q, a.T_world_trunk, b.q, b.T_world_trunk
    assert 0 < len(reused._qps) <= 4
