"""The dynamics preview's content: one motion simulated in MuJoCo beside its kinematic reference.

Run off the GUI threads by the studio's one preview service (studio/preview_service.py).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from engine.motion import Motion
from engine.robot import Robot
from studio import world

log = logging.getLogger(__name__)

DEBOUNCE_S = 0.4  # [s] quiet time after the last edit before an automatic re-simulation
SETTLE_S = 0.3  # [s] simulated past the motion's end, so a late fall shows


@dataclass(frozen=True, eq=False)
class Simulated:
    """One simulated motion beside its kinematic reference, on one grid.

    Attributes:
        version: the session version that was simulated; motion: that motion.
        times: (N,) [s]; Ts_ref, Ts_dyn: (N, J+1, 4, 4) [m] reference and simulated poses.
        fell, fall_time [s] (None if it stood), fall_reason; chi: mean segment position error
        [m] over the grid (for display; the enhancer's χ is the job's).
    """

    version: int
    motion: Motion
    times: np.ndarray
    Ts_ref: np.ndarray
    Ts_dyn: np.ndarray
    fell: bool
    fall_time: float | None
    fall_reason: str
    wall_s: float

    def index_at(self, t: float) -> int:
        """The grid index nearest time t [s]."""
        return int(np.clip(np.searchsorted(self.times, t), 0, len(self.times) - 1))

    def segment_error(self, t: float) -> np.ndarray:
        """Per-segment position error |p_dyn − p_ref| (J+1,) [m] at time t [s]."""
        i = self.index_at(t)
        return np.linalg.norm(self.Ts_dyn[i, :, :3, 3] - self.Ts_ref[i, :, :3, 3], axis=-1)

    @property
    def mean_error(self) -> float:
        """Mean segment position error over the grid [m]."""
        d = self.Ts_dyn[..., :3, 3] - self.Ts_ref[..., :3, 3]
        return float(np.linalg.norm(d, axis=-1).mean())


def simulate_motion(robot: Robot, model, motion: Motion, version: int = 0) -> Simulated:
    """Simulate ``motion`` once (batched rollout) and sample its reference on the same grid."""
    from engine.dynamics import simulate

    t0 = time.perf_counter()
    times = model.sample_times(motion.duration + SETTLE_S)
    rollout = simulate(model, motion, times)
    Ts_dyn = rollout.Ts_world_segment[0]
    Ts_ref = world.reference_poses(robot, motion, np.minimum(times, motion.duration))
    # the studio draws the reference from its own start pose: put the simulation in that frame
    T_ref_dyn = Ts_ref[0, 0] @ np.linalg.inv(Ts_dyn[0, 0])
    Ts_dyn = np.einsum("ij,nsjk->nsik", T_ref_dyn, Ts_dyn)
    fell = bool(rollout.fell[0])
    return Simulated(
        version,
        motion,
        np.asarray(rollout.times),
        Ts_ref,
        Ts_dyn,
        fell,
        float(rollout.fall_time[0]) if fell else None,
        rollout.fall_reason[0],
        time.perf_counter() - t0,
    )
