"""The *CoM over support* guarantee of an IK solve: the balance task is soft, so a long drag can
pull the centre of mass off the support sole; then the pose goes back along the way from the
start pose (joint angles interpolated, the support foot held where it is) to the farthest one
whose centre of mass is still over the sole."""

from __future__ import annotations

import numpy as np

from engine.robot import Robot

BISECTIONS = 12  # the stop is found to 1/4096 of the way from the start to the solved pose
_NEXT4 = np.array([1, 2, 3, 0])  # the next corner of a 4-cornered sole


def sole_polygon(robot: Robot, support: str, T_world_support: np.ndarray) -> np.ndarray:
    """The support sole's corners (4, 2) [m], world xy, counter-clockwise, from the foot's own
    collision box posed at T_world_support (4, 4) [m]."""
    box = robot.description.segment(support).own_box
    world = np.array(box.bottom_corners()) @ T_world_support[:3, :3].T + T_world_support[:3, 3]
    xy = world[:, :2]
    nxt = xy[_NEXT4]  # each corner's successor
    area = np.sum(xy[:, 0] * nxt[:, 1] - nxt[:, 0] * xy[:, 1])
    return xy if area > 0 else xy[::-1]


def inside(polygon: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` (2,) lies in the convex counter-clockwise ``polygon`` (n, 2) (edges in)."""
    corners = np.asarray(polygon, dtype=float).tolist()
    x, y = (float(v) for v in np.asarray(point, dtype=float)[:2])
    for (ax, ay), (bx, by) in zip(corners, corners[1:] + corners[:1], strict=True):
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < -1e-12:
            return False
    return True


def keep_com_over_sole(probot, robot: Robot, names, q_start: np.ndarray, support: str,
                       T_world_support: np.ndarray) -> str:  # fmt: skip
    """If the placo robot's pose has its CoM off the support sole, move it back to the farthest
    pose between ``q_start`` (J,) [rad] and it that keeps the CoM over the sole (the support held
    at T_world_support (4, 4) [m]); returns what it did ("" when nothing was needed)."""
    polygon = sole_polygon(robot, support, T_world_support)
    if inside(polygon, probot.com_world()[:2]):
        return ""
    q_end = np.array([probot.get_joint(n) for n in names])

    def pose(t: float) -> bool:
        for name, value in zip(names, q_start + t * (q_end - q_start), strict=True):
            probot.set_joint(name, float(value))
        probot.update_kinematics()
        probot.set_T_world_frame(support, T_world_support)
        probot.update_kinematics()
        return inside(polygon, probot.com_world()[:2])

    if not pose(0.0):
        pose(1.0)
        return "the centre of mass was already off the support sole at the start"
    lo, hi = 0.0, 1.0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pose(mid) else (lo, mid)
    pose(lo)
    return (
        f"CoM over support: stopped at {100 * lo:.0f}% of the way, where the centre of mass "
        f"is still over the {support.replace('_', ' ')} sole"
    )
