"""Prefix reuse: variants started from the nominal's saved full state equal full re-simulation."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from engine.dynamics import DynamicModel, SimSettings, record_nominal, simulate, simulate_norm
from engine.dynamics.prefix import save_steps
from engine.errors import SimulationError
from engine.kinematics import kinematic_reference
from engine.motion import Motion
from engine.robot import load_robot


@pytest.fixture(scope="module")
def setup():
    robot = load_robot("khr1-21")
    model = DynamicModel(robot)
    rng = np.random.default_rng(7)
    home = robot.joints.home
    inner = [home + 0.06 * rng.standard_normal(home.shape) for _ in range(3)]
    theta = np.clip([home, *inner, home], robot.joints.lower, robot.joints.upper)
    motion = Motion(robot.name, robot.joints.names, theta, [0.25] * 4, ["left_foot"] * 4)
    rollout, nominal = record_nominal(model, motion)
    ref = kinematic_reference(robot, motion, rollout.times)
    return robot, model, motion, rollout, nominal, ref


def variants_of(motion):
    """One angle and one interval perturbation per keyframe k = 1…K (as a gradient makes them)."""
    out = []
    for k in range(1, motion.n_phases + 1):
        theta = motion.theta.copy()
        theta[k, 11] += 0.01
        out.append(Motion(motion.robot, motion.joints, theta, motion.tau, motion.support))
        tau = motion.tau.copy()
        tau[k - 1] += 0.01
        out.append(Motion(motion.robot, motion.joints, motion.theta, tau, motion.support))
    return out


def test_prefix_reuse_equals_full_simulation_on_chi(setup):
    robot, model, motion, rollout, nominal, ref = setup
    variants = variants_of(motion) + [motion]
    full = simulate_norm(model, variants, ref, with_residuals=True)
    pre = simulate_norm(model, variants, ref, with_residuals=True, prefix=nominal)
    np.testing.assert_allclose(pre.chi, full.chi, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pre.residuals, full.residuals, rtol=0, atol=1e-9)
    assert np.all(full.chi[:-1] != full.chi[-1])  # every variant really differs
    assert pre.fell.tolist() == full.fell.tolist()
    # keyframe k's variants start at t_{k-1}: fewer steps the later they change
    assert pre.steps[-1] == 0 and np.all(pre.steps[:-1] < full.steps[:-1])
    first_step_after = np.floor(motion.times[:-1] / model.timestep + 1e-9) + 1
    expected = full.steps[0] - np.repeat(first_step_after, 2)
    np.testing.assert_array_equal(pre.steps[:-1], expected)
    assert pre.steps.sum() < 0.65 * full.steps.sum()


def test_prefix_reuse_is_bit_identical_on_poses(setup):
    robot, model, motion, rollout, nominal, ref = setup
    variants = variants_of(motion)
    a = simulate(model, variants, rollout.times)
    b = simulate(model, variants, rollout.times, prefix=nominal)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.quaternions, b.quaternions)
    np.testing.assert_array_equal(a.sole_contact, b.sole_contact)


def test_a_variant_with_another_start_pose_is_simulated_from_rest(setup):
    robot, model, motion, rollout, nominal, ref = setup
    theta = motion.theta.copy()
    theta[0, 0] += 0.01
    moved = Motion(motion.robot, motion.joints, theta, motion.tau, motion.support)
    pre = simulate(model, moved, rollout.times, prefix=nominal)
    assert pre.steps[0] == nominal.sample_steps[-1] + 1
    np.testing.assert_array_equal(pre.positions, simulate(model, moved, rollout.times).positions)


def test_prefix_needs_the_nominals_grid(setup):
    robot, model, motion, rollout, nominal, ref = setup
    with pytest.raises(SimulationError, match="grid"):
        simulate(model, motion, rollout.times[:-1], prefix=nominal)


def test_the_nominal_pickles(setup):

    nominal = setup[4]
    again = pickle.loads(pickle.dumps(nominal))
    np.testing.assert_array_equal(again.saved_rows, nominal.saved_rows)


@pytest.mark.parametrize("stop_on_fall", [True, False])
def test_prefix_reuse_of_a_falling_nominal_equals_full_simulation(setup, stop_on_fall):
    robot, model, motion, rollout, _, ref = setup
    if not stop_on_fall:
        model = DynamicModel(robot, SimSettings(stop_on_fall=False))
    theta = motion.theta.copy()
    theta[2:4] = np.clip(theta[2:4] + 0.6, robot.joints.lower, robot.joints.upper)
    falling = Motion(motion.robot, motion.joints, theta, motion.tau, motion.support)
    fell_rollout, fell_nominal = record_nominal(model, falling, rollout.times)
    assert fell_rollout.fell[0]
    variants = variants_of(falling)
    full = simulate_norm(model, variants, ref)
    pre = simulate_norm(model, variants, ref, prefix=fell_nominal)
    np.testing.assert_allclose(pre.chi, full.chi, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(pre.fall_time, full.fall_time)
    if stop_on_fall:
        assert full.fell.all() and pre.steps.sum() < full.steps.sum()
    else:
        assert full.steps.min() == full.steps.max()  # nobody stopped early


def test_a_keyframe_time_rounded_into_its_step_starts_variants_there(setup):
    robot, model, *_ = setup
    home = robot.joints.home
    theta = np.array([home, home + 0.05, home - 0.05, home + 0.05, home, home])
    tau = [0.6, 0.4, 0.5, 0.4, 0.3]  # keyframe 4 at 0.6+0.4+0.5+0.4 = 1.9000000000000001 s
    m = Motion(robot.name, robot.joints.names, theta, tau, ["left_foot"] * 5)
    M = int(model.steps_of(model.sample_times(m.duration))[-1]) + 1
    ctrl = model.controls(m, M)
    later = m.theta.copy()
    later[5, 0] += 0.01
    moved = model.controls(Motion(m.robot, m.joints, later, m.tau, m.support), M)
    m_star = int(np.argmax(np.any(moved != ctrl, axis=1)))
    assert m_star == 950  # step 950 (1.9 s) is already a hair into phase 5 in floating point
    saved = save_steps(model, m, M)
    assert 950 in saved and 951 in saved and set(range(0, M, 50)) <= set(saved.tolist())
    with pytest.raises(SimulationError, match="save_steps"):
        SimSettings(save_steps=0)
