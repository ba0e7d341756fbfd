"""Writes the MuJoCo model (MJCF) of a robot description: floor, servos, soles, home keyframe."""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from engine.robot.description import Box, JointSpec, RobotDescription, SegmentSpec
from engine.robot.meshes import mesh_files
from engine.robot.mjcf_options import (
    FLOOR_BOX_HALF,
    NO_FLOOR_CONTYPE,
    ServoLaw,
    extra_actuators,
    foot_segments,
    play_joint,
    servo_law,
    sole_geoms,
    sole_mesh,
)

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
    contact, condim = desc.foot["contact"].value, int(desc.foot["condim"].value)
    impratio = float(desc.floor["impratio"].value)
    extra = f' impratio="{fmt(impratio)}"' if impratio != 1.0 else ""
    option = (
        f'  <option timestep="{fmt(sim.timestep)}" integrator="{sim.integrator}" '
        f'cone="{sim.cone}"{extra}'
    )
    option += '><flag multiccd="disable"/></option>' if contact == "point" else "/>"
    lines = [
        f"<!-- Generated from {desc.source.name} (variant {desc.name}) by `gaitstudio models "
        "generate`. Do not edit: edit the table and regenerate. -->",
        f'<mujoco model="{desc.name}">',
        f'  <compiler angle="radian" meshdir="{mesh_dir}" autolimits="true"/>',
        option,
        "  <default>",
        f'    <geom contype="{ROBOT_CONTYPE}" conaffinity="{ROBOT_CONAFFINITY}" '
        f'group="{COLLISION_GROUP}" solref="{fmt(*sim.solref)}" '
        f'friction="{fmt(*desc.floor_friction)}"'
        + (f' condim="{condim}"/>' if condim != 3 else "/>"),
        f'    <joint damping="{fmt(servo.damping)}" armature="{fmt(servo.value("armature"))}" '
        f'frictionloss="{fmt(servo.value("frictionloss"))}" limited="true"/>',
        "  </default>",
        "  <asset>",
    ]
    sources = sorted({b.source for s in desc.segments for b in s.boxes})
    lines += [f'    <mesh name="{n}" file="{n}.stl"/>' for n in sources]
    if contact == "point":
        lines += [sole_mesh(f, _sole_box(desc, f), fmt) for f in sorted(foot_segments(desc))]
    floor = 'type="plane" size="0 0 0.05"'
    if contact == "point":  # one GJK point needs a convex floor: a thin box, top face at z = 0
        hx, hy, hz = FLOOR_BOX_HALF
        floor = f'type="box" size="{fmt(hx, hy, hz)}" pos="{fmt(0.0, 0.0, -hz)}"'
    lines += [
        "  </asset>",
        "  <worldbody>",
        '    <light name="sun" pos="0 0 2" dir="0 0 -1" directional="true"/>',
        f'    <geom name="floor" {floor} contype="{FLOOR_CONTYPE}" '
        f'conaffinity="{FLOOR_CONAFFINITY}" group="0" rgba="0.8 0.8 0.8 1"/>',
    ]
    children: dict[str, list[JointSpec]] = {}
    for j in desc.joints:
        children.setdefault(j.parent, []).append(j)
    z0 = 0.0 if home_z is None else home_z
    lines += _body(desc, desc.segments[0], None, children, 2, (0.0, 0.0, z0))
    lines += ["  </worldbody>", "  <actuator>"]
    laws = {j.name: servo_law(desc, j.name) for j in desc.joints}
    for j in desc.joints:
        law = laws[j.name]
        tau = law.stall + law.kp * law.deadband
        lines.append(
            f'    <position name="{j.name}" joint="{j.name}" kp="{fmt(law.kp)}" '
            f'forcerange="{fmt(-tau, tau)}" ctrlrange="{fmt(j.lower, j.upper)}"/>'
        )
    extras = [(j, a) for j in desc.joints for a in extra_actuators(j, laws[j.name], fmt)]
    lines += [a for _, a in extras]
    lines.append("  </actuator>")
    if home_z is not None:
        q = [0.0, 0.0, home_z, 1.0, 0.0, 0.0, 0.0]
        for j in desc.joints:
            q += [j.home] + ([0.0] if laws[j.name].backlash > 0 else [])
        ctrl = [j.home for j in desc.joints] + [j.home for j, _ in extras]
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
        law = servo_law(desc, joint.name)
        own = _joint_extras(desc, law)
        out.append(
            f'{ind}  <joint name="{joint.name}" axis="{fmt(*joint.axis)}" '
            f'range="{fmt(joint.lower, joint.upper)}"{own}/>'
        )
        play = play_joint(joint, law, fmt)
        if play:
            out.append(f"{ind}  {play}")
    I = np.array(seg.inertia)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    out.append(
        f'{ind}  <inertial pos="{fmt(*seg.com)}" mass="{fmt(seg.mass)}" '
        f'fullinertia="{fmt(*full)}"/>'
    )
    contact = desc.foot["contact"].value
    sole = contact != "box" and seg.name in foot_segments(desc)
    for k, box in enumerate(seg.boxes):
        half = [s / 2 for s in box.size]
        off = f' contype="{NO_FLOOR_CONTYPE}"' if sole and box.source == seg.name else ""
        out.append(
            f'{ind}  <geom name="{seg.name}_collision{k}" type="box" size="{fmt(*half)}" '
            f'pos="{fmt(*box.centre)}"{off}/>'
        )
        out.append(
            f'{ind}  <geom name="{seg.name}_visual{k}" type="mesh" mesh="{box.source}" '
            f'pos="{fmt(*box.offset)}" contype="0" conaffinity="0" group="{VISUAL_GROUP}" '
            'mass="0" rgba="0.25 0.3 0.4 1"/>'
        )
    for fr in desc.frames:
        if fr.segment == seg.name:
            out.append(f'{ind}  <site name="{fr.name}" pos="{fmt(*fr.pos)}" size="0.004"/>')
    if sole:  # a welded child body: the fall detector reads only the segments' own boxes
        out.append(f'{ind}  <body name="{seg.name}_contact">')
        out += [
            f"{ind}    {g}" for g in sole_geoms(seg.name, _sole_box(desc, seg.name), contact, fmt)
        ]
        out.append(f"{ind}  </body>")
    for j in children.get(seg.name, []):
        out += _body(desc, desc.segment(j.child), j, children, depth + 1, j.pos)
    out.append(f"{ind}</body>")
    return out


def _joint_extras(desc: RobotDescription, law: ServoLaw) -> str:
    """Joint attributes where this joint's servo differs from the table's (default class)."""
    servo, out = desc.servo, ""
    for attr, mine, default in (
        ("damping", law.damping, servo.damping),
        ("armature", law.armature, servo.value("armature")),
        ("frictionloss", law.frictionloss, servo.value("frictionloss")),
    ):
        if mine != default:
            out += f' {attr}="{fmt(mine)}"'
    return out


def _sole_box(desc: RobotDescription, seg: str) -> Box:
    """The sole box of foot segment ``seg`` (its own box)."""
    return desc.segment(seg).own_box


def _home_height(xml: str, desc: RobotDescription, mesh_dir: str) -> float:
    """The trunk height [m] that puts the lower sole on the floor in the home pose."""
    spec = mujoco.MjSpec.from_string(xml, assets=_mesh_assets(desc, mesh_dir))
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    for j in desc.joints:
        data.qpos[model.joint(j.name).qposadr[0]] = j.home
    mujoco.mj_kinematics(model, data)
    soles = [f.name for f in desc.frames if f.name.endswith("_sole")]
    z = min(data.site(n).xpos[2] for n in soles)
    return round(-z, 9) if math.isfinite(z) else 0.0


def mesh_assets(desc: RobotDescription, mesh_dir: str = "meshes") -> dict[str, bytes]:
    """The visual meshes as MuJoCo assets, for compiling generated MJCF text in memory."""

    return {f"{mesh_dir}/{k}": v for k, v in mesh_files(desc).items()}


def _mesh_assets(desc: RobotDescription, mesh_dir: str) -> dict[str, bytes]:

    return {f"{mesh_dir}/{k}": v for k, v in mesh_files(desc).items()} | mesh_files(desc)
