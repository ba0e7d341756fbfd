"""Small test rigs built from a robot's own model pieces: one servo with a pendulum, one foot.

- ``servo_rig`` (the bench of Rhoban's BAM identification, method.md §9): one joint's servo
  (its law, play hinge, dead-band and punch actuators exactly as in the robot model) driving a
  pendulum of mass [kg] at length [m] about a horizontal axis; angle 0 = hanging down.
- ``foot_rig``: one foot's sole (the robot's contact model: box, corners or point, its
  friction and condim) carrying ``mass`` [kg] on the floor, free to slide and to turn about
  the vertical (qpos: x, y, z [m], yaw [rad]; it cannot tip, so one contact point can carry it).

Both are simulated with ``mujoco.rollout`` (batched, native): ``rollout_rig``.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout

from engine.robot.description import RobotDescription
from engine.robot.mjcf import fmt
from engine.robot.mjcf_options import (
    FLOOR_BOX_HALF,
    extra_actuators,
    play_joint,
    servo_law,
    sole_geoms,
    sole_mesh,
)


def servo_rig(desc: RobotDescription, joint: str, mass: float, length: float) -> mujoco.MjModel:
    """One servo of ``desc`` (joint ``joint``'s law) driving a pendulum (mass [kg], length [m])."""
    spec = next(j for j in desc.joints if j.name == joint)
    law = servo_law(desc, joint)
    j = replace(spec, axis=(0.0, 1.0, 0.0), limits_deg=(-150.0, 150.0))
    play = play_joint(j, law, fmt) or ""
    tau = law.stall + law.kp * law.deadband
    r = 0.005
    xml = f"""<mujoco model="servo_rig">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{fmt(desc.simulation.timestep)}" integrator="{desc.simulation.integrator}"/>
  <worldbody>
    <body name="arm" pos="0 0 0.5">
      <joint name="{j.name}" axis="0 1 0" range="{fmt(j.lower, j.upper)}" limited="true"
        damping="{fmt(law.damping)}" armature="{fmt(law.armature)}"
        frictionloss="{fmt(law.frictionloss)}"/>
      {play}
      <geom type="sphere" size="{fmt(r)}" pos="0 0 {fmt(-length)}" mass="{fmt(mass)}"
        contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <position name="{j.name}" joint="{j.name}" kp="{fmt(law.kp)}" forcerange="{fmt(-tau, tau)}"
      ctrlrange="{fmt(j.lower, j.upper)}"/>
{chr(10).join(extra_actuators(j, law, fmt))}
  </actuator>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def rig_angle(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """The pendulum's angle (...,) [rad] from rig qpos (..., nq): servo hinge + play hinge."""
    return np.sum(qpos[..., : model.nq], axis=-1)


def foot_rig(desc: RobotDescription, foot: str, mass: float) -> mujoco.MjModel:
    """Foot segment ``foot``'s sole carrying ``mass`` [kg] on the floor (x, y, z, yaw free)."""
    contact = desc.foot["contact"].value
    condim = int(desc.foot["condim"].value)
    box = desc.segment(foot).own_box
    cx, cy, cz = box.centre
    hz = box.size[2] / 2
    if contact == "box":
        hx, hy = box.size[0] / 2, box.size[1] / 2
        geoms = [f'<geom type="box" size="{fmt(hx, hy, hz)}" pos="{fmt(cx, cy, cz)}" mass="0"/>']
        asset, flag = "", "/>"
    else:
        geoms = sole_geoms(foot, box, contact, fmt)
        asset = f"<asset>{sole_mesh(foot, box, fmt)}</asset>" if contact == "point" else ""
        flag = '><flag multiccd="disable"/></option>' if contact == "point" else "/>"
    fx, fy, fz = FLOOR_BOX_HALF
    mu = desc.floor_friction
    xml = f"""<mujoco model="foot_rig">
  <option timestep="{fmt(desc.simulation.timestep)}" integrator="{desc.simulation.integrator}"
    cone="{desc.simulation.cone}" impratio="{fmt(float(desc.floor["impratio"].value))}"{flag}
  <default><geom condim="{condim}" friction="{fmt(*mu)}" solref="{fmt(*desc.simulation.solref)}"/>
  </default>
  {asset}
  <worldbody>
    <geom name="floor" type="box" size="{fmt(fx, fy, fz)}" pos="0 0 {fmt(-fz)}"/>
    <body name="foot" pos="{fmt(-cx, -cy, -(cz - hz))}">
      <joint name="x" type="slide" axis="1 0 0"/><joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/><joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="{fmt(cx, cy, cz)}" mass="{fmt(mass)}" diaginertia="1e-4 1e-4 1e-4"/>
      {" ".join(geoms)}
    </body>
  </worldbody>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def rollout_rig(
    model: mujoco.MjModel, ctrl: np.ndarray, xfrc: np.ndarray | None = None
) -> np.ndarray:
    """qpos (B, nstep, nq) of B rig runs from qpos0 at rest under ``ctrl`` (B, nstep, nu) and
    optional applied body wrenches ``xfrc`` (B, nstep, nbody·6) [N, N·m]."""
    ctrl = np.asarray(ctrl, dtype=float)
    b, nstep = ctrl.shape[:2]
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    control_spec = mujoco.mjtState.mjSTATE_CTRL
    control = ctrl.reshape(b, nstep, -1)
    if xfrc is not None:
        control_spec |= mujoco.mjtState.mjSTATE_XFRC_APPLIED
        control = np.concatenate([control, np.asarray(xfrc, dtype=float)], axis=2)
    state, _ = rollout.rollout(
        model, data, np.tile(state0, (b, 1)), control, control_spec=control_spec,
        nstep=nstep,
    )  # fmt: skip
    return state[:, :, 1 : 1 + model.nq]  # state row: time, qpos, …


__all__ = ["foot_rig", "rig_angle", "rollout_rig", "servo_rig"]
