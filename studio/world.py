"""World poses of a motion for display and posing: the engine's kinematic reference, sampled."""

from __future__ import annotations

import numpy as np

from engine.kinematics.rotations import invert_transforms
from engine.motion import Motion
from engine.robot import Robot


def reference_poses(robot: Robot, motion: Motion, times: np.ndarray) -> np.ndarray:
    """Ts_world_segment (N, J+1, 4, 4) [m] at ``times`` (N,) [s], support foot held per phase."""
    from engine.kinematics.reference import kinematic_reference

    return kinematic_reference(robot, motion, np.asarray(times, dtype=float)).Ts_world_segment


def keyframe_poses(robot: Robot, motion: Motion) -> np.ndarray:
    """Ts_world_segment (K+1, J+1, 4, 4) [m] of every keyframe (at the keyframe times t_k)."""
    return reference_poses(robot, motion, motion.times)


class KeyframePoser:
    """Keyframe world poses of successive motions (the kinematic reference at t_k, §2), reusing
    the trunk-frame poses of keyframes whose angles did not change (one edited key per drag)."""

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._theta: np.ndarray | None = None  # (K+1, J) [rad] of the cached rows
        self._Ts_trunk: np.ndarray | None = None  # (K+1, J+1, 4, 4) [m], trunk at identity
        self._trunk0: tuple[tuple, np.ndarray] | None = None  # (key, T_world_trunk (4, 4) [m])

    def poses(self, motion: Motion) -> np.ndarray:
        """Ts_world_segment (K+1, J+1, 4, 4) [m] of every keyframe of ``motion``."""
        from engine.kinematics.placement import initial_trunk_pose

        robot, theta = self._robot, np.asarray(motion.theta, dtype=float)
        if self._theta is None or self._theta.shape != theta.shape:
            Ts = robot.segment_poses(theta)
        else:
            Ts = self._Ts_trunk.copy()
            rows = np.flatnonzero(np.any(theta != self._theta, axis=1))
            if rows.size:
                Ts[rows] = robot.segment_poses(theta[rows])
        self._theta, self._Ts_trunk = theta.copy(), Ts
        key0 = (theta[0].tobytes(), motion.support[0])
        if self._trunk0 is None or self._trunk0[0] != key0:
            self._trunk0 = (key0, initial_trunk_pose(robot, theta[0], motion.support[0]))
        u = [robot.segment_index(s) for s in motion.support]
        T_world_trunk = np.empty((theta.shape[0], 4, 4))
        T_world_trunk[0] = self._trunk0[1]
        for k, uk in enumerate(u):  # A_k = T_world_trunk(t_k-1) T_trunk_u(Θ_k-1), held to t_k
            A = T_world_trunk[k] @ Ts[k, uk]
            T_world_trunk[k + 1] = A @ invert_transforms(Ts[k + 1, uk])
        return T_world_trunk[:, None] @ Ts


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
