"""World poses of a motion for display and posing: the engine's kinematic reference, sampled."""

from __future__ import annotations

import numpy as np

from engine.motion import Motion
from engine.robot import Robot


def reference_poses(robot: Robot, motion: Motion, times: np.ndarray) -> np.ndarray:
    """Ts_world_segment (N, J+1, 4, 4) [m] at ``times`` (N,) [s], support foot held per phase."""
    from engine.kinematics.reference import kinematic_reference

    return kinematic_reference(robot, motion, np.asarray(times, dtype=float)).Ts_world_segment


def keyframe_poses(robot: Robot, motion: Motion) -> np.ndarray:
    """Ts_world_segment (K+1, J+1, 4, 4) [m] of every keyframe (at the keyframe times t_k)."""
    return reference_poses(robot, motion, motion.times)


def key_support(motion: Motion, k: int) -> str:
    """The segment held while keyframe k is posed: the phase ending at k (the first phase for 0)."""
    return motion.support[max(k - 1, 0)]


def com_world(robot: Robot, Ts_world_segment: np.ndarray) -> np.ndarray:
    """Whole-body centre of mass (3,) [m] of one posed robot (J+1, 4, 4)."""
    masses, coms = _mass_table(robot)
    p = np.einsum("sij,sj->si", Ts_world_segment[:, :3, :3], coms) + Ts_world_segment[:, :3, 3]
    return (masses[:, None] * p).sum(axis=0) / masses.sum()


def _mass_table(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Segment masses (J+1,) [kg] and CoM positions (J+1, 3) [m] in segment frames (MuJoCo's)."""
    m = robot.mj_model
    ids = robot.mj_body_ids
    return np.array(m.body_mass[ids]), np.array(m.body_ipos[ids])
