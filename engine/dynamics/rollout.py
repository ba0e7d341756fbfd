"""The result of simulating a batch of motions: Γ_Dyn on the sample grid, falls, sole contacts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def poses_from_pq(positions: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """Poses (..., 4, 4) [m] from positions (..., 3) [m] and unit w x y z quaternions (..., 4)."""
    p = np.asarray(positions, dtype=float)
    w, x, y, z = np.moveaxis(np.asarray(quaternions, dtype=float), -1, 0)
    T = np.zeros(p.shape[:-1] + (4, 4))
    T[..., 0, 0] = 1 - 2 * (y * y + z * z)
    T[..., 0, 1] = 2 * (x * y - w * z)
    T[..., 0, 2] = 2 * (x * z + w * y)
    T[..., 1, 0] = 2 * (x * y + w * z)
    T[..., 1, 1] = 1 - 2 * (x * x + z * z)
    T[..., 1, 2] = 2 * (y * z - w * x)
    T[..., 2, 0] = 2 * (x * z - w * y)
    T[..., 2, 1] = 2 * (y * z + w * x)
    T[..., 2, 2] = 1 - 2 * (x * x + y * y)
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


@dataclass(frozen=True, eq=False)
class Rollout:
    """Γ_Dyn of B simulations on one sample grid.

    Attributes:
        times: sample times (N,) [s], multiples of the model's timestep.
        positions: segment origins (B, N, J+1, 3) [m], world frame, robot.segment_names order.
        quaternions: segment orientations (B, N, J+1, 4), unit quaternions w x y z.
        fell: whether each simulation fell (B,).
        fall_time: time of the first sample at which it counted as fallen (B,) [s], nan if not.
        fall_reason: why ("trunk low", "trunk tilted", "<segment> touched the floor",
            "simulation unstable"), "" if it did not fall (B,).
        sole_contact: whether each sole touches the floor (B, N, S), S = len(sole_names).
        sole_names: the sole frames, e.g. ("left_sole", "right_sole").
        segment_names: the J+1 segment names.
        steps: physics steps actually simulated for each simulation (B,).
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    fell: np.ndarray
    fall_time: np.ndarray
    fall_reason: tuple[str, ...]
    sole_contact: np.ndarray
    sole_names: tuple[str, ...]
    segment_names: tuple[str, ...]
    steps: np.ndarray

    def __post_init__(self) -> None:
        b, n = self.positions.shape[:2]
        if self.times.shape != (n,) or self.quaternions.shape[:3] != self.positions.shape[:3]:
            raise ValueError(
                f"Rollout: times {self.times.shape}, positions {self.positions.shape}, "
                f"quaternions {self.quaternions.shape} disagree"
            )
        if self.fell.shape != (b,) or self.fall_time.shape != (b,) or len(self.fall_reason) != b:
            raise ValueError(f"Rollout: fall arrays must be ({b},)")
        for a in (self.times, self.positions, self.quaternions, self.fell, self.fall_time):
            a.setflags(write=False)
        self.sole_contact.setflags(write=False)
        self.steps.setflags(write=False)

    @property
    def n_sims(self) -> int:
        """B, the number of simulations."""
        return int(self.positions.shape[0])

    @property
    def Ts_world_segment(self) -> np.ndarray:
        """Segment poses (B, N, J+1, 4, 4) [m] (computed on each access: cache it if reused)."""
        return poses_from_pq(self.positions, self.quaternions)

    def final_poses(self) -> np.ndarray:
        """Segment poses at the last sample (B, J+1, 4, 4) [m]."""
        return poses_from_pq(self.positions[:, -1], self.quaternions[:, -1])

    def take(self, index: int) -> Rollout:
        """The rollout of simulation ``index`` alone (B = 1)."""
        s = slice(index, index + 1)
        return Rollout(
            self.times,
            self.positions[s].copy(),
            self.quaternions[s].copy(),
            self.fell[s].copy(),
            self.fall_time[s].copy(),
            self.fall_reason[s],
            self.sole_contact[s].copy(),
            self.sole_names,
            self.segment_names,
            self.steps[s].copy(),
        )
