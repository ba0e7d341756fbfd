"""Fixtures for the KHR-1 format tests: the two robot variants and small motions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from engine.motion import Motion
from engine.robot import load_robot

GOLDEN = Path(__file__).parent / "golden"


@pytest.fixture(scope="session")
def khr1():
    """The 17-servo KHR-1."""
    return load_robot("khr1")


@pytest.fixture(scope="session")
def khr1_21():
    """The 21-servo variant (extra joints on channels 4, 10, 18, 24)."""
    return load_robot("khr1-21")


def two_pose_motion(robot, tau: float) -> Motion:
    """Home, then head yaw +30°, left hip pitch +10°, right knee +20° (model degrees)."""
    theta = np.tile(robot.joints.home, (2, 1))
    for name, deg in (("head_yaw", 30.0), ("left_hip_pitch", 10.0), ("right_knee", 20.0)):
        theta[1, robot.joints.index(name)] += np.radians(deg)
    return Motion(robot.name, robot.joints.names, theta, [tau], ("left_foot",), name="一歩")


def sway_motion(robot, n_keys: int = 6, seed: int = 0) -> Motion:
    """A random but in-range motion of ``n_keys`` keyframes around home (±15° per joint)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.joints.lower, robot.joints.upper
    theta = robot.joints.home + np.radians(rng.uniform(-15, 15, (n_keys, robot.n_joints)))
    theta = np.clip(theta, lo, hi)
    tau = rng.uniform(0.08, 0.6, n_keys - 1)
    support = tuple(rng.choice(["left_foot", "right_foot"], n_keys - 1))
    return Motion(robot.name, robot.joints.names, theta, tau, support, name="sway")
