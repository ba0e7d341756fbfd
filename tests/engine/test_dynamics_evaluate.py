"""simulate_norm's χ and residuals are engine.norm's, computed from the recorded quaternions."""

from __future__ import annotations

import numpy as np
import pytest

from engine.dynamics import DynamicModel, simulate, simulate_norm
from engine.dynamics.evaluate import evaluate_rollout, weighted_errors
from engine.dynamics.rollout import poses_from_pq
from engine.kinematics import kinematic_reference
from engine.motion import Motion
from engine.norm import Weights, chi, residuals
from engine.robot import load_robot


@pytest.fixture(scope="module")
def case():
    robot = load_robot("khr1")
    model = DynamicModel(robot)
    rng = np.random.default_rng(5)
    home = robot.joints.home
    motions = []
    for _ in range(3):
        inner = [home + 0.08 * rng.standard_normal(home.shape) for _ in range(2)]
        theta = np.clip([home, *inner, home], robot.joints.lower, robot.joints.upper)
        motions.append(Motion(robot.name, robot.joints.names, theta, [0.2] * 3, ["left_foot"] * 3))
    times = model.sample_times(0.6)
    ref = kinematic_reference(robot, motions[0], times)
    return robot, model, motions, ref


def test_simulate_norm_equals_the_norm_of_the_rollout(case):
    robot, model, motions, ref = case
    rollout = simulate(model, motions, ref.times)
    weights = Weights.default(robot).group("feet", 5.0, 0.5)
    for w in (None, weights):
        ev = simulate_norm(model, motions, ref, w, with_residuals=True)
        r = residuals(ref.Ts_world_segment, rollout.Ts_world_segment, ref.times, w)
        np.testing.assert_allclose(ev.residuals, r, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            ev.chi, chi(ref.Ts_world_segment, rollout.Ts_world_segment, ref.times, w), rtol=1e-12
        )
        c, rr = evaluate_rollout(rollout, ref, w, with_residuals=True)
        np.testing.assert_array_equal(c, ev.chi)
        np.testing.assert_array_equal(rr, ev.residuals)
    np.testing.assert_allclose(ev.final_Ts_world_segment, rollout.final_poses(), atol=1e-15)
    assert ev.steps.tolist() == rollout.steps.tolist()


def test_quaternion_error_matches_the_matrix_log_also_near_pi():
    rng = np.random.default_rng(0)
    q_ref = rng.standard_normal((6, 2, 4))
    q_ref /= np.linalg.norm(q_ref, axis=-1, keepdims=True)
    q_dyn = q_ref.copy()
    q_dyn[0, 0] = -q_dyn[0, 0]  # the same rotation: zero error
    angles = np.array([1e-9, 0.3, 2.0, np.pi - 1e-6, 3.0])
    axis = np.array([0.6, 0.0, 0.8])
    for i, a in enumerate(angles, start=1):  # q_dyn = q_ref ⊗ (rotation by a about axis)
        d = np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * axis])
        w0, v0 = q_ref[i, 0, 0], q_ref[i, 0, 1:]
        q_dyn[i, 0] = np.concatenate(
            [[w0 * d[0] - v0 @ d[1:]], w0 * d[1:] + d[0] * v0 + np.cross(v0, d[1:])]
        )
    p = np.zeros((6, 2, 3))
    err = weighted_errors(
        np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), p, q_ref, p[None], q_dyn[None], np.ones((2, 6))
    )
    err = err[0] / np.sqrt(np.array([0.5, 1, 1, 1, 1, 0.5]))[:, None, None]
    np.testing.assert_allclose(err[0, 0, 3:], 0, atol=1e-15)
    for i, a in enumerate(angles, start=1):
        np.testing.assert_allclose(err[i, 0, 3:], a * axis, atol=1e-9)
    Ts_ref, Ts_dyn = poses_from_pq(p, q_ref), poses_from_pq(p, q_dyn)
    r = residuals(Ts_ref, Ts_dyn[None], np.arange(6.0), np.ones((2, 6)))[0].reshape(6, 2, 6)
    r = r / np.sqrt(np.array([0.5, 1, 1, 1, 1, 0.5]))[:, None, None]
    np.testing.assert_allclose(err, r, atol=1e-7)
