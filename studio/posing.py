"""Cartesian posing: a gizmo target for one segment → joint angles, through the engine's IK."""

from __future__ import annotations

import logging

import numpy as np

from engine.ik import PoseSolver
from engine.robot import Robot

log = logging.getLogger(__name__)


def make_solver(robot: Robot):
    """A PoseSolver (placo) for ``robot``; not thread-safe, the Session's lock guards it."""

    return PoseSolver(robot)


def solve(
    solver,
    robot: Robot,
    q: np.ndarray,
    Ts_world_segment: np.ndarray,
    support: str,
    segment: str,
    T_world_target: np.ndarray,
    com: bool = True,
    upright: bool = True,
):
    """Solve for ``segment`` at T_world_target (4, 4) [m] from pose q (J,) [rad] with ``support``
    held where it is in Ts_world_segment (J+1, 4, 4); returns the solver's IKResult."""
    T_world_trunk = Ts_world_segment[robot.segment_index("trunk")]
    targets = {segment: np.asarray(T_world_target, dtype=float)}
    result = solver.solve(
        np.asarray(q, dtype=float), T_world_trunk, support, targets, com=com,
        trunk_upright=upright, interactive=True,
    )  # fmt: skip
    if not result.reached:
        log.info("IK for %s did not reach its target: %s", segment, result.message)
    return result
