"""Writes the URDF (Pinocchio/placo) of a robot description: same frames, masses and limits."""

from __future__ import annotations

import numpy as np

from engine.robot.description import RobotDescription
from engine.robot.mjcf import fmt


def build_urdf(desc: RobotDescription, mesh_dir: str = "meshes") -> str:
    """The URDF text of ``desc``; mesh paths are relative to the URDF file."""
    effort = desc.servo.value("stall_torque")
    velocity = desc.servo.value("no_load_speed")
    out = [
        '<?xml version="1.0"?>',
        f"<!-- Generated from {desc.source.name} (variant {desc.name}) by `gaitstudio models "
        "generate`. Do not edit: edit the table and regenerate. -->",
        f'<robot name="{desc.name}">',
    ]
    for seg in desc.segments:
        I = np.array(seg.inertia)
        out += [
            f'  <link name="{seg.name}">',
            "    <inertial>",
            f'      <origin xyz="{fmt(*seg.com)}" rpy="0 0 0"/>',
            f'      <mass value="{fmt(seg.mass)}"/>',
            f'      <inertia ixx="{fmt(I[0, 0])}" ixy="{fmt(I[0, 1])}" ixz="{fmt(I[0, 2])}" '
            f'iyy="{fmt(I[1, 1])}" iyz="{fmt(I[1, 2])}" izz="{fmt(I[2, 2])}"/>',
            "    </inertial>",
        ]
        for box in seg.boxes:
            out += [
                "    <visual>",
                f'      <origin xyz="{fmt(*box.offset)}" rpy="0 0 0"/>',
                f'      <geometry><mesh filename="{mesh_dir}/{box.source}.stl"/></geometry>',
                "    </visual>",
                "    <collision>",
                f'      <origin xyz="{fmt(*box.centre)}" rpy="0 0 0"/>',
                f'      <geometry><box size="{fmt(*box.size)}"/></geometry>',
                "    </collision>",
            ]
        out.append("  </link>")
    for j in desc.joints:
        out += [
            f'  <joint name="{j.name}" type="revolute">',
            f'    <parent link="{j.parent}"/>',
            f'    <child link="{j.child}"/>',
            f'    <origin xyz="{fmt(*j.pos)}" rpy="0 0 0"/>',
            f'    <axis xyz="{fmt(*j.axis)}"/>',
            f'    <limit lower="{fmt(j.lower)}" upper="{fmt(j.upper)}" effort="{fmt(effort)}" '
            f'velocity="{fmt(velocity)}"/>',
            "  </joint>",
        ]
    for fr in desc.frames:
        out += [
            f'  <link name="{fr.name}"/>',
            f'  <joint name="{fr.name}_fixed" type="fixed">',
            f'    <parent link="{fr.segment}"/>',
            f'    <child link="{fr.name}"/>',
            f'    <origin xyz="{fmt(*fr.pos)}" rpy="0 0 0"/>',
            "  </joint>",
        ]
    out.append("</robot>")
    return "\n".join(out) + "\n"
