"""Support segments for imported motions: board files do not store which foot carries the robot."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import RobotLike
    from engine.robot import Robot


LIFT_M = 0.002  # a sole more than 2 mm above the other one is lifted


def guess_support(robot_like: RobotLike, theta: np.ndarray) -> tuple[str, ...]:
    """Support segment (K,) per phase, from which sole is lifted at the keyframes.

    Phase k's support is the foot opposite the one lifted at keyframe k, else at keyframe k−1;
    where both feet are down at both ends (a weight shift), the foot opposite the next lift (or
    the last one before). Heights are taken in the trunk frame.

    Args:
        robot_like: a Robot (forward kinematics and sole frames; callers check it is one).
        theta: keyframes (K+1, J) [rad] in ``robot.joints`` order.
    """
    robot = cast("Robot", robot_like)
    soles = list(robot.sole_frames.values())
    n_phases = theta.shape[0] - 1
    if len(soles) < 2:
        return (soles[0][0] if soles else robot.segment_names[0],) * n_phases
    (seg_a, p_a), (seg_b, p_b) = soles[:2]
    Ts_trunk_segment = robot.segment_poses(theta)  # (K+1, J+1, 4, 4)
    z = []
    for seg, p in ((seg_a, p_a), (seg_b, p_b)):
        T = Ts_trunk_segment[:, robot.segment_index(seg)]
        z.append(T[:, 2, :3] @ p + T[:, 2, 3])  # sole height (K+1,) [m]
    dz = z[0] - z[1]
    # the standing foot at each keyframe, None where both are down
    standing = [seg_b if d > LIFT_M else seg_a if d < -LIFT_M else None for d in dz]
    out = []
    for k in range(1, n_phases + 1):
        ahead = [s for s in standing[k + 1 :] if s]
        behind = [s for s in standing[: k - 1] if s]
        pick = standing[k] or standing[k - 1] or (ahead[:1] or behind[-1:] or [seg_a])[0]
        out.append(pick)
    return tuple(out)
