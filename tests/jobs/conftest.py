"""Shared fixtures for the job tests: a store in a temporary data directory, a small motion."""

from __future__ import annotations

import numpy as np
import pytest

from engine.jobs import JobStore
from engine.motion import Motion
from engine.robot import load_robot
from tests.jobs.procs import kill_started


@pytest.fixture(scope="session")
def robot():
    """The KHR-1 (21 servos)."""
    return load_robot("khr1-21")


@pytest.fixture
def home_motion(robot) -> Motion:
    """Two 0.5 s phases standing in the home pose."""
    theta = np.tile(robot.joints.home, (3, 1))
    return Motion(robot.name, robot.joints.names, theta, [0.5, 0.5], ("left_foot",) * 2, name="h")


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    """Whatever a test started (workers, serve and its workers) is gone when it ends."""
    yield
    kill_started()


@pytest.fixture
def store(tmp_path):
    """A fresh job store in a temporary data directory."""
    with JobStore.open(tmp_path) as s:
        yield s


def same_motion(a: Motion, b: Motion) -> bool:
    """Equal motions as the native format keeps them: angles to 1e-10° (≈ 2e-12 rad), the
    rest (intervals, supports, joints, robot, order, meta) exactly."""
    return (
        a.robot == b.robot
        and a.joints == b.joints
        and a.support == b.support
        and a.order == b.order
        and a.meta == b.meta
        and np.allclose(a.theta, b.theta, rtol=0.0, atol=1e-11)
        and np.array_equal(a.tau, b.tau)
    )
