"""Support segments for imported motions: board files do not store which foot carries the robot."""

from __future__ import annotations

import numpy as np

DOUBLE_SUPPORT_M = 0.002  # soles within 2 mm of each other: both on the floor, keep the last one


def guess_support(robot, theta: np.ndarray) -> tuple[str, ...]:
    """Support segment (K,) per phase: the foot whose sole is lower at the phase's end keyframe.

    Args:
        robot: a Robot (forward kinematics and sole frames).
        theta: keyframes (K+1, J) [rad] in ``robot.joints`` order.
    """
    soles = list(robot.sole_frames.values())
    if len(soles) < 2 or theta.shape[0] < 2:
        foot = soles[0][0] if soles else robot.segment_names[0]
        return (foot,) * (theta.shape[0] - 1)
    Ts_trunk_segment = robot.segment_poses(theta)  # (K+1, J+1, 4, 4), trunk frame
    heights = []
    for segment, p_segment in soles[:2]:
        T = Ts_trunk_segment[:, robot.segment_index(segment)]
        heights.append(T[:, 2, :3] @ p_segment + T[:, 2, 3])  # (K+1,) [m]
    out, current = [], soles[0][0]
    for k in range(1, theta.shape[0]):
        dz = heights[0][k] - heights[1][k]
        if abs(dz) > DOUBLE_SUPPORT_M:
            current = soles[0][0] if dz < 0 else soles[1][0]
        out.append(current)
    return tuple(out)
