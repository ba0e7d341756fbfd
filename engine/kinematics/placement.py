"""Where the robot stands at t = 0: the trunk pose that puts the soles of keyframe 0 on the floor.

The rule (the dynamic model uses the same function for MuJoCo's initial state):

1. Forward kinematics of ``q0`` with the trunk at the identity gives every sole frame's pose
   T_trunk_sole (the sole frames are ``robot.sole_frames``: a segment plus an offset [m] in it,
   oriented as that segment).
2. The trunk orientation is chosen so that the support sole is level with yaw 0:
   R_world_sole = I, i.e. R_world_trunk = R_trunk_soleᵀ.
3. The trunk position is chosen so that the support sole's origin is at z = 0 and the midpoint of
   the two soles' origins (left_sole, right_sole) has x = y = 0. With a single sole frame, that
   sole's origin is put at the world origin.

The other sole is wherever the chain puts it; in a symmetric double-support pose it is level at
z = 0 as well.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from engine.errors import MotionError
from engine.kinematics.rotations import invert_transforms, quaternion_wxyz

if TYPE_CHECKING:
    from engine.robot import Robot


def sole_frame_of(robot: Robot, support: str) -> str:
    """Name of the sole frame for ``support``: a sole frame name or the segment that carries it."""
    soles = robot.sole_frames
    if support in soles:
        return support
    for name, (segment, _) in soles.items():
        if segment == support:
            return name
    carriers = sorted({seg for seg, _ in soles.values()})
    raise MotionError(
        f"support {support!r} has no sole frame on robot {robot.name}; "
        f"sole frames: {sorted(soles)}, on segments {carriers}"
    )


def sole_poses(robot: Robot, Ts_world_segment: np.ndarray) -> dict[str, np.ndarray]:
    """World poses T_world_sole (..., 4, 4) of each sole frame from Ts (..., J+1, 4, 4)."""
    Ts = np.asarray(Ts_world_segment, dtype=float)
    out = {}
    for name, (segment, pos) in robot.sole_frames.items():
        T_segment_sole = np.eye(4)
        T_segment_sole[:3, 3] = pos
        out[name] = Ts[..., robot.segment_index(segment), :, :] @ T_segment_sole
    return out


def initial_trunk_pose(robot: Robot, q0: np.ndarray, support: str) -> np.ndarray:
    """T_world_trunk (4, 4) [m] for the robot at rest in ``q0`` (J,) [rad] on the floor.

    ``support`` is the segment (e.g. ``left_foot``) or sole frame (``left_sole``) standing level at
    z = 0 with yaw 0; the midpoint of the two soles' xy is at the world origin (module docstring).
    """
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (robot.n_joints,):
        raise MotionError(f"q0 must be ({robot.n_joints},) [rad], got shape {q0.shape}")
    if not np.all(np.isfinite(q0)):
        raise MotionError(f"q0 has non-finite angles: {q0.tolist()}")
    support_sole = sole_frame_of(robot, support)
    T_trunk_sole = sole_poses(robot, robot.segment_poses(q0))
    T_world_trunk = invert_transforms(T_trunk_sole[support_sole])  # support sole at identity
    T_world_sole = {name: T_world_trunk @ T for name, T in T_trunk_sole.items()}
    mid_xy = np.mean([T[:2, 3] for T in T_world_sole.values()], axis=0)
    T_world_trunk[:2, 3] -= mid_xy
    return T_world_trunk


def initial_qpos(robot: Robot, q0: np.ndarray, support: str) -> np.ndarray:
    """MuJoCo qpos (7+J,) [x y z qw qx qy qz, q] at ``initial_trunk_pose``, joints ``q0`` [rad]."""
    T_world_trunk = initial_trunk_pose(robot, q0, support)
    qpos = np.empty(7 + robot.n_joints)
    qpos[:3] = T_world_trunk[:3, 3]
    qpos[3:7] = quaternion_wxyz(T_world_trunk[:3, :3])
    qpos[7:] = np.asarray(q0, dtype=float)
    return qpos
