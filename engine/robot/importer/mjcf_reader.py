"""Reads an MJCF robot through MuJoCo's own compiler into the importer's source bodies."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import trimesh

from engine.robot.importer.source import (
    BALL,
    FREE,
    HINGE,
    SLIDE,
    ImportModelError,
    SourceBody,
    SourceJoint,
    SourceModel,
    placed,
    pose,
    primitive_mesh,
)

_KINDS = {0: FREE, 1: BALL, 2: SLIDE, 3: HINGE}
_PRIMITIVES = {
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
}


def read_mjcf(path: Path, home_key: str = "home") -> SourceModel:
    """The source bodies of the MJCF at ``path`` at zero joint angles (root at its ``qpos0``)."""
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as e:
        raise ImportModelError(f"{path}: MuJoCo could not load it: {e}") from e
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    for j in range(m.njnt):  # free and ball joints keep qpos0 (their identity or placement)
        if m.jnt_type[j] in (0, 1):
            adr, n = m.jnt_qposadr[j], 7 if m.jnt_type[j] == 0 else 4
            d.qpos[adr : adr + n] = m.qpos0[adr : adr + n]
    mujoco.mj_kinematics(m, d)
    home = _home(m, home_key)
    coupled = _coupled(m)
    servo = _actuators(m)
    roots = [b for b in range(1, m.nbody) if m.body_parentid[b] == 0]
    if len(roots) != 1:
        names = [_name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in roots]
        raise ImportModelError(
            f"{path}: {len(roots)} bodies hang from the world ({names}): one robot expected"
        )
    bodies = []
    for b in range(1, m.nbody):
        joints = []
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            name = _name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            dof = m.jnt_dofadr[j]
            values = dict(servo.get(j, {}))
            values |= {
                "damping": float(m.dof_damping[dof]),
                "armature": float(m.dof_armature[dof]),
                "frictionloss": float(m.dof_frictionloss[dof]),
            }
            joints.append(
                SourceJoint(
                    name=name,
                    kind=_KINDS[int(m.jnt_type[j])],
                    axis=np.array(d.xaxis[j]),
                    anchor=np.array(d.xanchor[j]),
                    range=_range(m, j) if m.jnt_limited[j] else None,
                    home=float(home[m.jnt_qposadr[j]]) if home is not None else 0.0,
                    servo=values,
                    actuated=j in servo,
                    coupled=coupled.get(j, ""),
                )
            )
        collision, visual = _geoms(m, d, b)
        I_principal = np.diag(m.body_inertia[b])
        R = d.ximat[b].reshape(3, 3)
        bodies.append(
            SourceBody(
                name=_name(m, mujoco.mjtObj.mjOBJ_BODY, b),
                parent=int(m.body_parentid[b]) - 1,
                pose=pose(d.xmat[b].reshape(3, 3).copy(), d.xpos[b].copy()),
                joints=tuple(joints),
                mass=float(m.body_mass[b]),
                com=np.array(d.xipos[b]),
                inertia=R @ I_principal @ R.T,
                collision=collision,
                visual=visual,
                sites={
                    _name(m, mujoco.mjtObj.mjOBJ_SITE, s): np.array(d.site_xpos[s])
                    for s in range(m.nsite)
                    if m.site_bodyid[s] == b
                },
            )
        )
    root_joints = bodies[roots[0] - 1].joints
    floating = len(root_joints) == 1 and root_joints[0].kind == FREE
    return SourceModel(path, "mjcf", tuple(bodies), floating, m.nu > 0, "" if floating else "world")


def _range(m: mujoco.MjModel, j: int) -> tuple[float, float]:
    """Joint j's range (lo, hi) [rad] (a hinge's, in radians: MuJoCo compiles degrees)."""
    lo, hi = m.jnt_range[j]
    return float(lo), float(hi)


def _name(m: mujoco.MjModel, kind: mujoco.mjtObj, i: int) -> str:
    name = mujoco.mj_id2name(m, kind, i)
    return name or f"{str(kind).split('_')[-1].lower()}{i}"


def _home(m: mujoco.MjModel, key: str) -> np.ndarray | None:
    """The qpos of keyframe ``key`` (the source's home pose), or None."""
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, key)
    return None if k < 0 else np.array(m.key_qpos[k])


def _coupled(m: mujoco.MjModel) -> dict[int, str]:
    """Joints an equality constraint ties to another joint (not driven on their own)."""
    out = {}
    for e in range(m.neq):
        if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and m.eq_active0[e]:
            a, b = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            for j, other in ((a, b), (b, a)):
                if j >= 0:
                    what = (
                        "fixed" if other < 0 else f"to {_name(m, mujoco.mjtObj.mjOBJ_JOINT, other)}"
                    )
                    out[j] = f"an <equality> ties it {what}"
    return out


def _actuators(m: mujoco.MjModel) -> dict[int, dict[str, float]]:
    """Servo values by joint id from the actuators that drive a joint: a position actuator's
    gain kp [N·m/rad] and force range (stall torque [N·m]); a motor's ctrl range × gear."""
    out: dict[int, dict[str, float]] = {}
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        j = int(m.actuator_trnid[a, 0])
        gain, bias = m.actuator_gainprm[a], m.actuator_biasprm[a]
        values: dict[str, float] = {}
        gear = abs(float(m.actuator_gear[a, 0])) or 1.0
        is_position = (
            m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
            and bias[1] == -gain[0]
            and gain[0] > 0
        )
        if is_position:
            values["kp"] = float(gain[0]) * gear * gear
        if m.actuator_forcelimited[a]:
            values["stall_torque"] = float(np.abs(m.actuator_forcerange[a]).max()) * gear
        elif not is_position and m.actuator_ctrllimited[a]:
            values["stall_torque"] = float(np.abs(m.actuator_ctrlrange[a]).max() * gain[0]) * gear
        out[j] = values
    return out


def _geoms(
    m: mujoco.MjModel, d: mujoco.MjData, b: int
) -> tuple[tuple[trimesh.Trimesh, ...], tuple[trimesh.Trimesh, ...]]:
    """The body's collision geoms and visual-only geoms (contype = conaffinity = 0), placed."""
    collision, visual = [], []
    for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
        kind = int(m.geom_type[g])
        if kind == int(mujoco.mjtGeom.mjGEOM_MESH):
            mesh_id = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mesh_id], m.mesh_vertnum[mesh_id]
            fa, fn = m.mesh_faceadr[mesh_id], m.mesh_facenum[mesh_id]
            mesh = trimesh.Trimesh(
                m.mesh_vert[va : va + vn], m.mesh_face[fa : fa + fn], process=False
            )
        elif kind in _PRIMITIVES:
            mesh = primitive_mesh(_PRIMITIVES[kind], m.geom_size[g])
        else:  # planes, height fields, SDFs: no body shape to keep
            continue
        T = pose(d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g])
        is_collision = m.geom_contype[g] != 0 or m.geom_conaffinity[g] != 0
        (collision if is_collision else visual).append(placed(mesh, T))
    return tuple(collision), tuple(visual)
