"""Kinematics over the robot's forward kinematics: placement, reference Ψ_Kin, keyframe poses,
centre of mass, rotations."""

from engine.kinematics.com import com_world
from engine.kinematics.keyframes import KeyframePoser, key_support
from engine.kinematics.placement import initial_qpos, initial_trunk_pose, sole_frame_of, sole_poses
from engine.kinematics.reference import (
    Reference,
    anchor_chain,
    kinematic_reference,
    reference_grid,
)
from engine.kinematics.rotations import (
    exp_so3,
    invert_transforms,
    log_so3,
    quaternion_wxyz,
    rotation_z,
    yaw_of,
)

__all__ = [
    "KeyframePoser",
    "Reference",
    "anchor_chain",
    "com_world",
    "exp_so3",
    "initial_qpos",
    "initial_trunk_pose",
    "invert_transforms",
    "key_support",
    "kinematic_reference",
    "log_so3",
    "quaternion_wxyz",
    "reference_grid",
    "rotation_z",
    "sole_frame_of",
    "sole_poses",
    "yaw_of",
]
