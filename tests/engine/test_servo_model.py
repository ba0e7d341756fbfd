"""The generated MuJoCo model stands, and its servos behave as the parameter table says."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from mujoco.batch import Batch

from engine.robot import load_robot

STEP = math.radians(20.0)


@pytest.fixture(scope="module", params=["khr1", "khr1-21"])
def robot(request):
    return load_robot(request.param)


def test_robot_released_in_home_pose_stands_for_5_s(robot):
    m = robot.mj_model
    batch = Batch(m, nsim=1, nthread=1)
    batch.reset(keyframe=m.key("home").id)
    nstep = round(5.0 / m.opt.timestep)
    out = batch.rollout(nstep, record=("qpos",))
    qpos = out["qpos"][0]
    drift = np.linalg.norm(qpos[:, :3] - robot.home_qpos()[:3], axis=1).max()
    assert drift < 0.005
    # still upright and at the same height: no fall
    assert abs(qpos[-1, 2] - robot.home_qpos()[2]) < 0.005
    data = batch.get_data(0)
    mujoco.mj_forward(m, data)
    touching = {m.body(m.geom_bodyid[g]).name for c in data.contact[: data.ncon] for g in c.geom}
    assert {"left_foot", "right_foot"} <= touching
    assert touching <= {"world", "left_foot", "right_foot"}  # the floor is the world body


def _fixed_base_model(robot) -> mujoco.MjModel:
    """The robot hung in the air: the trunk welded to the world (free joint removed)."""
    spec = mujoco.MjSpec.from_file(str(robot.entry.mjcf))
    trunk = spec.body("trunk")
    trunk.pos = [0.0, 0.0, 0.6]
    spec.delete(spec.joint("root"))
    spec.delete(spec.key("home"))
    return spec.compile()


def test_each_servo_holds_a_commanded_20_degree_step(robot):
    m = _fixed_base_model(robot)
    J = robot.n_joints
    home = np.asarray(robot.joints.home)
    # one simulation per joint: that joint steps by 20° (away from its nearer limit)
    room_up = robot.joints.upper - home
    step = np.where(room_up >= STEP, STEP, -STEP)
    targets = np.tile(home, (J, 1))
    targets[np.arange(J), np.arange(J)] += step
    batch = Batch(m, nsim=J, nthread=0)
    batch.reset()
    batch.bind("qpos")[:] = home
    nstep = round(1.0 / m.opt.timestep)
    control = np.repeat(targets[:, None, :], nstep, axis=1)
    out = batch.rollout(nstep, control=control, record=("qpos",))
    final = out["qpos"][:, -1, :]
    error = np.abs(final - targets)
    worst = dict(zip(robot.joints.names, np.degrees(error.max(1)), strict=True))
    assert np.degrees(error.max()) < 1.5, worst


def _servo_rig(robot, joint: str, blocked: bool) -> mujoco.MjModel:
    """One servo of the generated model driving a light horn, optionally blocked at its limit."""
    src = robot.mj_model
    jid, aid = src.joint(joint).id, src.actuator(joint).id
    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # ranges below are radians
    spec.option.timestep = src.opt.timestep
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = src.opt.integrator
    horn = spec.worldbody.add_body(name="horn")
    horn.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], mass=1e-3)
    hinge = horn.add_joint(name="servo", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    hinge.damping = [src.dof_damping[src.jnt_dofadr[jid]], 0, 0]
    hinge.armature = src.dof_armature[src.jnt_dofadr[jid]]
    hinge.frictionloss = src.dof_frictionloss[src.jnt_dofadr[jid]]
    hinge.range = [0.0, 0.01] if blocked else [-4.0, 4.0]
    hinge.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    act = spec.add_actuator(name="servo", target="servo", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=src.actuator_gainprm[aid, 0])
    act.forcerange = src.actuator_forcerange[aid]
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return spec.compile()


@pytest.mark.parametrize("joint", ["left_knee", "head_yaw"])
def test_servo_no_load_speed_and_stall_torque_match_the_table(robot, joint):
    servo = robot.description.servo
    nstep = round(0.5 / robot.mj_model.opt.timestep)
    free = _servo_rig(robot, joint, blocked=False)
    b = Batch(free, nsim=1, nthread=1)
    b.reset()
    out = b.rollout(nstep, control=np.full((1, nstep, 1), 3.0), record=("qvel",))
    speed = out["qvel"][0, :, 0].max()
    assert speed == pytest.approx(servo.value("no_load_speed"), rel=0.05)

    blocked = _servo_rig(robot, joint, blocked=True)
    b = Batch(blocked, nsim=1, nthread=1)
    b.reset()
    out = b.rollout(nstep, control=np.full((1, nstep, 1), STEP), record=("qfrc_constraint",))
    # at rest against the stop, the stop carries all the servo's torque: the stall torque
    held = -out["qfrc_constraint"][0, -1, 0]
    assert held == pytest.approx(servo.value("stall_torque"), rel=0.05)
