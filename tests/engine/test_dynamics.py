"""Ψ_Dyn: the robot at rest stands, a violent motion falls (reported, no exception), batches
equal single simulations, blocks and chunks do not change results, bad input is refused."""

from __future__ import annotations

import copy
import dataclasses

import mujoco
import numpy as np
import pytest

from engine.dynamics import DynamicModel, SimSettings, poses_from_pq, simulate
from engine.dynamics.falls import check_samples, lowest_points
from engine.dynamics.sim_settings import FallCriteria
from engine.errors import MotionError, SimulationError
from engine.kinematics import kinematic_reference
from engine.motion import Motion
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def model(robot):
    return DynamicModel(robot)


def motion_of(robot, theta, tau, name=""):
    return Motion(robot.name, robot.joints.names, theta, tau, ["left_foot"] * len(tau), name=name)


def wobble(robot, seed, n=3, amplitude=0.12, tau=0.25):
    """A gentle motion: home → n random small poses → home."""
    rng = np.random.default_rng(seed)
    home = robot.joints.home
    inner = [home + amplitude * rng.standard_normal(home.shape) for _ in range(n)]
    theta = np.clip([home, *inner, home], robot.joints.lower, robot.joints.upper)
    return motion_of(robot, theta, [tau] * (n + 1), name=f"wobble {seed}")


def violent(robot):
    """Swing every joint to a far limit in 0.1 s: the robot must fall."""
    home = robot.joints.home
    far = np.where(
        robot.joints.upper - home > home - robot.joints.lower,
        robot.joints.upper,
        robot.joints.lower,
    )
    return motion_of(robot, np.array([home, far, far]), [0.1, 0.9], name="violent")


def test_released_in_home_pose_it_stands(robot, model):
    home = robot.joints.home
    motion = motion_of(robot, np.array([home, home]), [1.5])
    r = simulate(model, motion)
    assert not r.fell[0] and np.isnan(r.fall_time[0]) and r.fall_reason == ("",)
    trunk = r.positions[0, :, 0]
    assert np.ptp(trunk[:, 2]) < 1e-3 and np.max(np.abs(trunk[:, :2] - trunk[0, :2])) < 1e-3
    assert r.sole_contact[0].all()  # both soles on the floor throughout
    assert r.times[0] == 0.0 and r.times[-1] == pytest.approx(1.5)


def test_starts_at_rest_exactly_on_the_kinematic_reference(robot, model):
    motion = wobble(robot, 0)
    r = simulate(model, motion)
    ref = kinematic_reference(robot, motion, r.times)
    np.testing.assert_allclose(r.Ts_world_segment[0, 0], ref.Ts_world_segment[0], atol=1e-9)
    soles_z = [r.positions[0, 0, robot.segment_index(s), 2] for s in ("left_foot", "right_foot")]
    assert min(soles_z) > 0  # foot frames above the floor, the soles on it


def test_violent_motion_falls_and_is_reported_with_its_time(robot, model):
    r = simulate(model, [violent(robot), wobble(robot, 1)])
    assert r.fell.tolist() == [True, False]
    assert 0.0 < r.fall_time[0] < 1.0 and r.fall_reason[0] != ""
    i = int(np.searchsorted(r.times, r.fall_time[0]))
    np.testing.assert_array_equal(
        r.positions[0, i:], np.broadcast_to(r.positions[0, i], r.positions[0, i:].shape)
    )
    assert r.steps[0] < r.steps[1]  # the fallen robot stopped being simulated


def test_batch_equals_single_simulations(robot, model):
    motions = [wobble(robot, s) for s in range(4)] + [violent(robot)]
    times = model.sample_times(1.0)
    batch = simulate(model, motions, times)
    for i, m in enumerate(motions):
        one = simulate(model, m, times)
        np.testing.assert_array_equal(one.positions[0], batch.positions[i])
        np.testing.assert_array_equal(one.quaternions[0], batch.quaternions[i])
        assert one.fell[0] == batch.fell[i] and one.steps[0] == batch.steps[i]


def test_blocks_chunks_and_groups_do_not_change_the_result(robot, model):
    motions = [wobble(robot, s) for s in range(5)]  # one lane per core vs one lane per chunk
    times = model.sample_times(1.0)
    base = simulate(model, motions, times)
    other = DynamicModel(robot, SimSettings(block_steps=7, chunk=2, nthread=1))
    again = simulate(other, motions, times)
    np.testing.assert_array_equal(base.positions, again.positions)
    np.testing.assert_array_equal(base.quaternions, again.quaternions)


def test_recorded_poses_are_mujocos(robot, model):
    motion = wobble(robot, 2)
    r = simulate(model, motion)
    data = mujoco.MjData(robot.mj_model)
    state = model.initial_state(motion)
    mujoco.mj_setState(robot.mj_model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    k = 3  # the fourth sample
    n = int(model.steps_of(r.times)[k])
    ctrl = model.controls(motion, n)
    for m in range(n):  # reference: n single steps (a test, not the engine)
        data.ctrl[:] = ctrl[m]
        mujoco.mj_step(robot.mj_model, data)
    mujoco.mj_kinematics(robot.mj_model, data)
    np.testing.assert_allclose(r.positions[0, k], data.xpos[robot.mj_body_ids], atol=1e-12)
    T = r.Ts_world_segment[0, k]
    np.testing.assert_allclose(
        T[:, :3, :3].reshape(-1, 9), data.xmat[robot.mj_body_ids], atol=1e-12
    )


def test_lowest_points_and_fall_criteria_by_hand(model):
    g = model.geometry
    nb = len(g.segment_names)
    corners = g.corners()  # (J+1, 8, 3) brute force
    pos = np.zeros((1, nb, 3))
    pos[..., 2] = 1.0  # everything 1 m up
    quat = np.tile([1.0, 0, 0, 0], (1, nb, 1))
    low = lowest_points(g, pos, quat)
    np.testing.assert_allclose(low[0], 1.0 + corners[..., 2].min(axis=1), atol=1e-15)
    flip = np.tile([0.0, 1.0, 0, 0], (1, nb, 1))  # 180° about x: z corners mirror
    np.testing.assert_allclose(lowest_points(g, pos, flip)[0], 1.0 - corners[..., 2].max(axis=1))
    q = np.random.default_rng(4).standard_normal((7, nb, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    R = poses_from_pq(np.zeros((7, nb, 3)), q)[..., :3, :3]
    brute = np.einsum("sjk,jck->sjc", R[..., 2, :], corners).min(axis=-1)
    np.testing.assert_allclose(lowest_points(g, np.zeros((7, nb, 3)), q), brute, atol=1e-15)
    crit = FallCriteria()
    ok = check_samples(g, crit, np.array(1.0), pos, quat)
    assert not ok.fallen.any()
    assert check_samples(g, crit, np.array(2.0), pos, quat).reason.tolist() == [1]  # low
    assert check_samples(g, crit, np.array(1.0), pos, flip).reason.tolist() == [2]  # tilted
    touch = pos.copy()
    head = g.segment_names.index("head")
    touch[0, head, 2] = -corners[head, :, 2].min() + 1e-4  # head box 0.1 mm above the floor
    assert check_samples(g, crit, np.array(1.0), touch, quat).reason.tolist() == [3 + head]


def test_poses_from_quaternions_match_mujoco():
    q = np.random.default_rng(3).standard_normal((5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    T = poses_from_pq(np.zeros((5, 3)), q)
    for qi, Ti in zip(q, T, strict=True):
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, qi)
        np.testing.assert_allclose(Ti[:3, :3].reshape(9), R, atol=1e-15)


def test_bad_input_is_refused_with_clear_errors(robot, model):
    good = wobble(robot, 0)
    with pytest.raises(SimulationError, match="multiples of the timestep"):
        simulate(model, good, np.array([0.0, 0.0031]))
    with pytest.raises(SimulationError, match="no motions"):
        simulate(model, [])
    with pytest.raises(MotionError, match="for robot 'khr1'"):
        simulate(model, dataclasses.replace(good, robot="khr1"))
    short = Motion(robot.name, good.joints[:-1], good.theta[:, :-1], good.tau, good.support)
    with pytest.raises(MotionError, match="joints"):
        simulate(model, short)
    wrong = dataclasses.replace(good, joints=tuple(reversed(good.joints)))
    with pytest.raises(MotionError, match="joints"):
        simulate(model, wrong)
    with pytest.raises(MotionError, match="non-finite"):
        simulate(
            model,
            dataclasses.replace(
                good, theta=np.where(good.theta == good.theta[1, 0], np.nan, good.theta)
            ),
        )
    with pytest.raises(SimulationError, match="sample_dt"):
        DynamicModel(robot, SimSettings(sample_dt=0.003))
    with pytest.raises(SimulationError, match="block_steps"):
        SimSettings(block_steps=0)
    with pytest.raises(SimulationError, match="max_tilt_deg"):
        FallCriteria(max_tilt_deg=-1)


def test_a_diverging_simulation_is_reported_as_a_fall_not_an_exception(
    robot, tmp_path, monkeypatch
):

    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to ./MUJOCO_LOG.TXT
    stiff = copy.copy(robot.mj_model)  # absurd servo gains, no torque limit, no damping
    stiff.actuator_gainprm[:, 0] *= 1e6
    stiff.actuator_biasprm[:, 1] *= 1e6
    stiff.actuator_forcelimited[:] = 0
    stiff.dof_damping[:] = 0
    model = DynamicModel(dataclasses.replace(robot, mj_model=stiff))
    home = robot.joints.home
    theta = np.array([home, np.clip(home + 0.3, robot.joints.lower, robot.joints.upper)])
    r = simulate(model, motion_of(robot, theta, [0.5]))
    assert r.fell[0] and r.fall_reason[0] == "simulation unstable" and r.fall_time[0] < 0.1
    assert np.all(np.isfinite(r.positions))
