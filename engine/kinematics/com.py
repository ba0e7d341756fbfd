"""The whole-body centre of mass of a posed robot, from the simulation model's mass table."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from engine.robot import Robot


def com_world(robot: Robot, Ts_world_segment: np.ndarray) -> np.ndarray:
    """Whole-body centre of mass (3,) [m] of one posed robot (J+1, 4, 4) [m]."""
    masses, coms = mass_table(robot)
    p = np.einsum("sij,sj->si", Ts_world_segment[:, :3, :3], coms) + Ts_world_segment[:, :3, 3]
    return (masses[:, None] * p).sum(axis=0) / masses.sum()


def mass_table(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Segment masses (J+1,) [kg] and CoM positions (J+1, 3) [m] in segment frames (MuJoCo's)."""
    m = robot.mj_model
    ids = robot.mj_body_ids
    return np.array(m.body_mass[ids]), np.array(m.body_ipos[ids])
