"""Support segments for imported motions: board files do not store which foot carries the robot."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import RobotLike
    from engine.robot import Robot


LIFT_M = 0.002  # a sole more than 2 mm above the other one is lifted


def guess_support(robot_like: RobotLike, theta: np.ndarray) -> tuple[str, ...]:
    """Support segment (K,) per phase, from which sole is lifted at the poses.

    Phase k's support is the foot opposite the one lifted at pose k, else at pose k−1. Where both
    feet are down at both ends, the phase lies in a run of such poses between two lifts: the
    landing of the last lifted foot (its support still) until that sole first comes level with
    or below the other, then the weight shift (the support of the next lift). Without a lift on
    one side the other side's support is taken. Heights are taken in the trunk frame.

    Args:
        robot_like: a Robot (forward kinematics and sole frames; callers check it is one).
        theta: poses (K+1, J) [rad] in ``robot.joints`` order.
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
    # the standing foot at each pose, None where both are down
    standing = [seg_b if d > LIFT_M else seg_a if d < -LIFT_M else None for d in dz]
    lifts = [i for i, s in enumerate(standing) if s]
    out = []
    for k in range(1, n_phases + 1):
        pick = standing[k] or standing[k - 1]
        if pick is None:
            before = [i for i in lifts if i < k - 1]
            after = [i for i in lifts if i > k]
            if not before or not after:
                near = after[:1] or before[-1:]
                pick = standing[near[0]] if near else seg_a
            else:
                b, a = before[-1], after[0]
                level = [j for j in range(b + 1, a) if dz[j] * np.sign(dz[b]) <= 0]
                split = level[0] if level else b + 1  # the landed sole's first level pose
                pick = standing[b] if k - 1 < split else standing[a]
        out.append(pick)
    return tuple(out)
