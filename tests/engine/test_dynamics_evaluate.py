"""simulate_norm's χ and residuals: engine.norm's to rounding, evaluate_rollout's bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from engine.dynamics import DynamicModel, SimSettings, simulate, simulate_norm
from engine.dynamics.scoring import evaluate_rollout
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
        # the quaternion form (engine.norm.pq) of the matrix form: equal to rounding
        np.testing.assert_allclose(ev.residuals, r, rtol=0, atol=1e-15)
        np.testing.assert_allclose(ev.chi, np.sqrt(np.sum(r * r, axis=1)), rtol=1e-13)
        np.testing.assert_allclose(
            ev.chi, chi(ref.Ts_world_segment, rollout.Ts_world_segment, ref.times, w), rtol=1e-12
        )
        c, rr = evaluate_rollout(rollout, ref, w, with_residuals=True)  # scored at once
        np.testing.assert_array_equal(c, ev.chi)  # bit-identical to scoring block by block
        np.testing.assert_array_equal(rr, ev.residuals)
    chunked = DynamicModel(robot, SimSettings(chunk=2))
    np.testing.assert_array_equal(simulate_norm(chunked, motions, ref, weights).chi, ev.chi)
    np.testing.assert_allclose(ev.final_Ts_world_segment, rollout.final_poses(), atol=1e-15)
    assert ev.steps.tolist() == rollout.steps.tolist()


@pytest.mark.parametrize("stop_on_fall", [True, False])
def test_a_falling_robot_is_scored_as_its_rollout(case, stop_on_fall):
    robot, _, motions, _ = case
    home = robot.joints.home
    far = np.where(robot.joints.upper - home > home - robot.joints.lower, robot.joints.upper,
                   robot.joints.lower)  # fmt: skip
    violent = Motion(
        robot.name, robot.joints.names, [home, far, far], [0.1, 0.9], ["left_foot"] * 2
    )
    model = DynamicModel(robot, SimSettings(stop_on_fall=stop_on_fall))
    batch = [motions[0], violent, motions[1]]
    times = model.sample_times(1.0)
    ref = kinematic_reference(robot, motions[0], times)
    rollout = simulate(model, batch, times)
    assert rollout.fell.tolist() == [False, True, False]
    ev = simulate_norm(model, batch, ref, with_residuals=True)
    c, r = evaluate_rollout(rollout, ref, with_residuals=True)  # held poses, if held, scored too
    np.testing.assert_array_equal(ev.residuals, r)
    np.testing.assert_array_equal(ev.chi, c)
    np.testing.assert_array_equal(ev.final_Ts_world_segment, rollout.final_poses())
    assert ev.fell.tolist() == [False, True, False]
