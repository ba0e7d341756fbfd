"""Writes the MuJoCo model (MJCF) of a robot description: floor, servos, soles, home keyframe."""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from engine.robot.description import JointSpec, RobotDescription, SegmentSpec

ROOT_JOINT = "root"
# Collision filtering: robot geoms collide with the floor only (no self-collision).
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0
FLOOR_CONTYPE, FLOOR_CONAFFINITY = 0, 1
VISUAL_GROUP, COLLISION_GROUP = 2, 3


def fmt(*values: float) -> str:
    """Numbers as MJCF/URDF text, 12 significant digits, no negative zero."""
    return " ".join(format(0.0 if v == 0 else float(v), ".12g") for v in values)


def build_mjcf(desc: RobotDescription, mesh_dir: str = "meshes") -> str:
    """The MJCF text of ``desc``; mesh files are looked up in ``mesh_dir`` beside the file."""
    xml = _document(desc, mesh_dir, home_z=None)
    z = _home_height(xml, desc, mesh_dir)
    return _document(desc, mesh_dir, home_z=z)


def _document(desc: RobotDescription, mesh_dir: str, home_z: float | None) -> str:
    sim, servo = desc.simulation, desc.servo
    lines = [
        f"<!-- Generated from {desc.source.name} (variant {desc.name}) by `gaitstudio models "
        "generate`. Do not edit: edit the table and regenerate. -->",
        f'<mujoco model="{desc.name}">',
        f'  <compiler angle="radian" meshdir="{mesh_dir}" autolimits="true"/>',
        f'  <option timestep="{fmt(sim.timestep)}" integrator="{sim.integrator}" '
        f'cone="{sim.cone}"/>',
        "  <default>",
        f'    <geom contype="{ROBOT_CONTYPE}" conaffinity="{ROBOT_CONAFFINITY}" '
        f'group="{COLLISION_GROUP}" solref="{fmt(*sim.solref)}" '
        f'friction="{fmt(*sim.floor_friction)}"/>',
        f'    <joint damping="{fmt(servo.damping)}" armature="{fmt(servo.value("armature"))}" '
        f'frictionloss="{fmt(servo.value("frictionloss"))}" limited="true"/>',
        "  </default>",
        "  <asset>",
    ]
    sources = sorted({b.source for s in desc.segments for b in s.boxes})
    lines += [f'    <mesh name="{n}" file="{n}.stl"/>' for n in sources]
    lines += [
        "  </asset>",
        "  <worldbody>",
        '    <light name="sun" pos="0 0 2" dir="0 0 -1" directional="true"/>',
        f'    <geom name="floor" type="plane" size="0 0 0.05" contype="{FLOOR_CONTYPE}" '
        f'conaffinity="{FLOOR_CONAFFINITY}" group="0" rgba="0.8 0.8 0.8 1"/>',
    ]
    children: dict[str, list[JointSpec]] = {}
    for j in desc.joints:
        children.setdefault(j.parent, []).append(j)
    z0 = 0.0 if home_z is None else home_z
    lines += _body(desc, desc.segments[0], None, children, 2, (0.0, 0.0, z0))
    lines += ["  </worldbody>", "  <actuator>"]
    tau = servo.value("stall_torque")
    for j in desc.joints:
        lines.append(
            f'    <position name="{j.name}" joint="{j.name}" kp="{fmt(servo.value("kp"))}" '
            f'forcerange="{fmt(-tau, tau)}" ctrlrange="{fmt(j.lower, j.upper)}"/>'
        )
    lines.append("  </actuator>")
    if home_z is not None:
        q = [0.0, 0.0, home_z, 1.0, 0.0, 0.0, 0.0] + [j.home for j in desc.joints]
        ctrl = [j.home for j in desc.joints]
        lines += [
            "  <keyframe>",
            f'    <key name="home" qpos="{fmt(*q)}" ctrl="{fmt(*ctrl)}"/>',
            "  </keyframe>",
        ]
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _body(
    desc: RobotDescription,
    seg: SegmentSpec,
    joint: JointSpec | None,
    children: dict[str, list[JointSpec]],
    depth: int,
    pos: tuple[float, ...],
) -> list[str]:
    ind = "  " * depth
    out = [f'{ind}<body name={quoteattr(seg.name)} pos="{fmt(*pos)}">']
    if joint is None:
        out.append(f'{ind}  <freejoint name="{ROOT_JOINT}"/>')
    else:
        out.append(
            f'{ind}  <joint name="{joint.name}" axis="{fmt(*joint.axis)}" '
            f'range="{fmt(joint.lower, joint.upper)}"/>'
        )
    I = np.array(seg.inertia)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    out.append(
        f'{ind}  <inertial pos="{fmt(*seg.com)}" mass="{fmt(seg.mass)}" '
        f'fullinertia="{fmt(*full)}"/>'
    )
    for k, box in enumerate(seg.boxes):
        half = [s / 2 for s in box.size]
        out.append(
            f'{ind}  <geom name="{seg.name}_collision{k}" type="box" size="{fmt(*half)}" '
            f'pos="{fmt(*box.centre)}"/>'
        )
        out.append(
            f'{ind}  <geom name="{seg.name}_visual{k}" type="mesh" mesh="{box.source}" '
            f'pos="{fmt(*box.offset)}" contype="0" conaffinity="0" group="{VISUAL_GROUP}" '
            'mass="0" rgba="0.25 0.3 0.4 1"/>'
        )
    for fr in desc.frames:
        if fr.segment == seg.name:
            out.append(f'{ind}  <site name="{fr.name}" pos="{fmt(*fr.pos)}" size="0.004"/>')
    for j in children.get(seg.name, []):
        out += _body(desc, desc.segment(j.child), j, children, depth + 1, j.pos)
    out.append(f"{ind}</body>")
    return out


def _home_height(xml: str, desc: RobotDescription, mesh_dir: str) -> float:
    """The trunk height [m] that puts the lower sole on the floor in the home pose."""
    spec = mujoco.MjSpec.from_string(xml, assets=_mesh_assets(desc, mesh_dir))
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    data.qpos[7:] = [j.home for j in desc.joints]
    mujoco.mj_kinematics(model, data)
    soles = [f.name for f in desc.frames if f.name.endswith("_sole")]
    z = min(data.site(n).xpos[2] for n in soles)
    return round(-z, 9) if math.isfinite(z) else 0.0


def _mesh_assets(desc: RobotDescription, mesh_dir: str) -> dict[str, bytes]:
    from engine.robot.meshes import mesh_files

    return {f"{mesh_dir}/{k}": v for k, v in mesh_files(desc).items()} | mesh_files(desc)
