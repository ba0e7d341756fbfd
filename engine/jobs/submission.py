"""Checking a job before it is queued: the motion, its robot and the enhancer's settings.

Everything a worker would trip over later is refused here, with the reason, so the queue only
ever holds jobs that can run.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import Any

import numpy as np

from engine.errors import EnhanceError, MotionError
from engine.motion import Motion

log = logging.getLogger(__name__)

ANGLE_TOLERANCE = 1e-9  # [rad] slack on joint limits (float round-off of stored angles)


def check_motion_for_robot(motion: Motion, robot: Any) -> None:
    """Refuse a motion the robot cannot play: wrong joints, non-finite values, out of limits."""
    where = f"motion {motion.name!r}" if motion.name else "motion"
    if tuple(motion.joints) != tuple(robot.joints.names):
        missing = sorted(set(robot.joints.names) - set(motion.joints))
        extra = sorted(set(motion.joints) - set(robot.joints.names))
        raise MotionError(
            f"{where}: joints do not match robot {robot.name} "
            f"(missing {missing}, unknown {extra}, or another order)"
        )
    theta, tau = np.asarray(motion.theta), np.asarray(motion.tau)
    if not np.all(np.isfinite(theta)):
        k, j = np.argwhere(~np.isfinite(theta))[0]
        raise MotionError(f"{where}: keyframe {k} joint {motion.joints[j]}: angle is {theta[k, j]}")
    if not np.all(np.isfinite(tau)) or np.any(tau <= 0):
        k = int(np.argwhere(~(np.isfinite(tau) & (tau > 0)))[0][0])
        raise MotionError(f"{where}: interval {k + 1} must be a positive time [s], got {tau[k]}")
    lo, hi = robot.joints.lower - ANGLE_TOLERANCE, robot.joints.upper + ANGLE_TOLERANCE
    bad = np.argwhere((theta < lo) | (theta > hi))
    if bad.size:
        k, j = bad[0]
        raise MotionError(
            f"{where}: keyframe {k} joint {motion.joints[j]}: {theta[k, j]:.4f} rad is outside "
            f"[{robot.joints.lower[j]:.4f}, {robot.joints.upper[j]:.4f}] rad"
        )
    segments = set(robot.segment_names)
    for k, name in enumerate(motion.support):
        if name not in segments:
            raise MotionError(
                f"{where}: phase {k + 1}: support {name!r} is not a segment of {robot.name}"
            )


def checked_settings(values: dict[str, Any]) -> dict[str, Any]:
    """The enhancer's settings from ``values`` (defaults filled in), validated; EnhanceError
    names the bad one. Returned as the full dict the job will store."""
    from engine.enhance import EnhanceSettings

    base = EnhanceSettings().to_dict()
    unknown = sorted(set(values) - set(base))
    if unknown:
        raise EnhanceError(f"unknown enhancer settings {unknown}; known: {sorted(base)}")
    settings = EnhanceSettings.from_dict({**base, **values})
    settings.validate()
    return settings.to_dict()


def prepare(motion: Motion, settings: dict[str, Any], robot_name: str | None = None) -> tuple:
    """(motion, full settings dict) ready to queue; raises the reason it cannot be queued."""
    from engine.jobs.runner import cached_robot

    if robot_name and robot_name != motion.robot:
        motion = replace(motion, robot=robot_name)
    robot = cached_robot(motion.robot)  # ModelError names the known robots
    check_motion_for_robot(motion, robot)
    return motion, checked_settings(settings)
