"""Keyframe world poses of successive motions (the kinematic reference at the keyframe times),
recomputed incrementally: an edit of one keyframe re-runs forward kinematics of that row only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from engine.kinematics.placement import initial_trunk_pose
from engine.kinematics.reference import anchor_chain
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.robot import Robot


def key_support(motion: Motion, k: int) -> str:
    """The segment held while keyframe k is posed: the phase ending at k (the first phase for 0)."""
    return motion.support[max(k - 1, 0)]


class KeyframePoser:
    """Keyframe world poses of successive motions (Γ_Kin at t_k, method.md §2), reusing the
    trunk-frame poses of keyframes whose angles did not change (one edited key per drag)."""

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._theta: np.ndarray | None = None  # (K+1, J) [rad] of the cached rows
        self._Ts_trunk: np.ndarray | None = None  # (K+1, J+1, 4, 4) [m], trunk at identity
        self._trunk0: tuple[tuple, np.ndarray] | None = None  # (key, T_world_trunk (4, 4) [m])

    def poses(self, motion: Motion) -> np.ndarray:
        """Ts_world_segment (K+1, J+1, 4, 4) [m] of every keyframe of ``motion``."""
        robot, theta = self._robot, np.asarray(motion.theta, dtype=float)
        if self._theta is None or self._Ts_trunk is None or self._theta.shape != theta.shape:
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
        u = np.array([robot.segment_index(s) for s in motion.support])
        _, T_world_trunk = anchor_chain(Ts, u, self._trunk0[1])
        return T_world_trunk[:, None] @ Ts
