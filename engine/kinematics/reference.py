"""The kinematic reference Ψ_Kin (method.md §2): what the animator meant, as world poses.

The servo angles θ(t) are the board's interpolation of the keyframes. The trunk pose is chosen
so that the unyielding segment u_k of phase k keeps the world pose it had when the phase began:

.. math::
    T_{world,u_k}(t) = A_k \\quad (t_{k-1} \\le t < t_k), \\qquad
    T_{world,trunk}(t) = A_k\\, T_{trunk,u_k}(\\theta(t))^{-1},

    A_1 = T_{world,trunk}(0)\\, T_{trunk,u_1}(\\Theta_0), \\qquad
    A_{k+1} = A_k\\, T_{trunk,u_k}(\\Theta_k)^{-1}\\, T_{trunk,u_{k+1}}(\\Theta_k),

so when the unyielding segment changes, the new one is frozen where the chain put it at t_k and
Γ_Kin stays continuous. Γ_j(t) = T_{world,j}(t) = T_{world,trunk}(t) T_{trunk,j}(θ(t)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from engine.errors import MotionError
from engine.kinematics.placement import initial_trunk_pose
from engine.kinematics.rotations import invert_transforms
from engine.motion import Motion, interpolate, phase_of

if TYPE_CHECKING:
    from engine.robot import Robot


@dataclass(frozen=True)
class Reference:
    """Γ_Kin sampled on a time grid.

    Attributes:
        times: sample times (N,) [s].
        q: interpolated servo angles (N, J) [rad].
        Ts_world_segment: world poses of all segments (N, J+1, 4, 4) [m], robot.segment_names order.
        support_index: index (in segment order) of the unyielding segment at each sample (N,).
    """

    times: np.ndarray
    q: np.ndarray
    Ts_world_segment: np.ndarray
    support_index: np.ndarray

    def __post_init__(self) -> None:
        n = self.times.shape[0]
        if self.q.shape[0] != n or self.Ts_world_segment.shape[:1] != (n,):
            raise ValueError(
                f"Reference: times {self.times.shape}, q {self.q.shape} and "
                f"Ts_world_segment {self.Ts_world_segment.shape} disagree on N"
            )
        if self.Ts_world_segment.shape[1:] != (self.q.shape[1] + 1, 4, 4):
            raise ValueError(
                f"Ts_world_segment must be (N, J+1, 4, 4), got {self.Ts_world_segment.shape}"
            )
        for a in (self.times, self.q, self.Ts_world_segment, self.support_index):
            a.setflags(write=False)

    @property
    def T_world_trunk(self) -> np.ndarray:
        """Trunk poses (N, 4, 4) [m]."""
        return self.Ts_world_segment[:, 0]


def reference_grid(motion: Motion, dt: float) -> np.ndarray:
    """The time grid 0, dt, 2dt, …, T (M,) [s]; T is appended when it is not a multiple of dt."""
    if not (np.isfinite(dt) and dt > 0):
        raise MotionError(f"time step dt must be finite and > 0 s, got {dt!r}")
    T = motion.duration
    n = int(np.floor(T / dt + 1e-9))
    grid = np.arange(n + 1) * dt
    if T - grid[-1] > 1e-9 * dt:
        grid = np.append(grid, T)
    else:
        grid[-1] = T
    return grid


def kinematic_reference(
    robot: Robot,
    motion: Motion,
    times: np.ndarray,
    T_world_trunk0: np.ndarray | None = None,
) -> Reference:
    """Ψ_Kin: Γ_Kin of every segment at ``times`` (N,) [s] (held at the final pose after T).

    Args:
        robot: the robot the motion is for (joint order = motion.joints).
        motion: the keyframe motion.
        times: sample times (N,) [s], any order, finite.
        T_world_trunk0: trunk pose (4, 4) [m] at t = 0; default ``initial_trunk_pose`` of
            keyframe 0 standing on the first phase's support segment.
    """
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or not np.all(np.isfinite(times)):
        raise MotionError(f"times must be a finite (N,) array [s], got shape {times.shape}")
    if tuple(motion.joints) != tuple(robot.joints.names):
        raise MotionError(f"motion joints {list(motion.joints)} differ from robot {robot.name}'s")
    unknown = [(k + 1, s) for k, s in enumerate(motion.support) if s not in robot.segment_names]
    if unknown:
        k, s = unknown[0]
        raise MotionError(f"keyframe {k}: unknown support segment {s!r}; {robot.segment_names}")
    u = np.array([robot.segment_index(s) for s in motion.support])  # (K,)
    if T_world_trunk0 is None:
        T_world_trunk0 = initial_trunk_pose(robot, motion.theta[0], motion.support[0])
    anchors = _phase_anchors(robot, motion, u, np.asarray(T_world_trunk0, dtype=float))
    q = interpolate(motion, times)  # (N, J)
    Ts_trunk_segment = robot.segment_poses(q)  # (N, J+1, 4, 4)
    k = phase_of(motion, times)  # (N,)
    idx = np.arange(times.shape[0])
    T_trunk_support = Ts_trunk_segment[idx, u[k]]  # (N, 4, 4)
    T_world_trunk = anchors[k] @ invert_transforms(T_trunk_support)  # (N, 4, 4)
    Ts_world_segment = T_world_trunk[:, None] @ Ts_trunk_segment
    return Reference(times.copy(), q, Ts_world_segment, u[k])


def _phase_anchors(robot: Robot, motion: Motion, u: np.ndarray, T_world_trunk0: np.ndarray):
    """World poses A_k (K, 4, 4) [m] of each phase's unyielding segment, frozen at t_{k-1}."""
    if T_world_trunk0.shape != (4, 4) or not np.all(np.isfinite(T_world_trunk0)):
        raise MotionError(
            f"T_world_trunk0 must be a finite (4, 4) pose, got {T_world_trunk0.shape}"
        )
    Ts_key = robot.segment_poses(motion.theta)  # (K+1, J+1, 4, 4), trunk at identity
    return anchor_chain(Ts_key, u, T_world_trunk0)[0]


def anchor_chain(
    Ts_key_trunk: np.ndarray, u: np.ndarray, T_world_trunk0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The anchor chain: (A_k (K, 4, 4), T_world_trunk at every keyframe t_k (K+1, 4, 4)) [m].

    ``Ts_key_trunk``: every keyframe's segment poses with the trunk at the identity
    (K+1, J+1, 4, 4) [m]; ``u``: each phase's unyielding segment index (K,); ``T_world_trunk0``:
    the trunk at t = 0 (4, 4) [m]. Keyframe k's trunk is where phase k's anchor puts it.
    """
    K = len(u)
    anchors = np.empty((K, 4, 4))
    T_world_trunk = np.empty((K + 1, 4, 4))
    T_world_trunk[0] = T_world_trunk0
    phases = np.arange(K)
    T_trunk_anchor = Ts_key_trunk[phases, u]  # (K, 4, 4): each phase's anchor at its start…
    T_anchor_trunk = invert_transforms(Ts_key_trunk[phases + 1, u])  # …and inverted at its end
    for k in range(K):
        np.matmul(T_world_trunk[k], T_trunk_anchor[k], out=anchors[k])
        np.matmul(anchors[k], T_anchor_trunk[k], out=T_world_trunk[k + 1])
    return anchors, T_world_trunk
