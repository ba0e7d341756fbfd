"""The dynamic model Ψ_Dyn's fixed parts: the MuJoCo model, its batches, initial states, controls.

The robot starts at rest in keyframe 0: joints at Θ_0, the trunk placed by
``engine.kinematics.placement.initial_trunk_pose`` so the support sole is level on the floor,
zero velocity, the servo targets at Θ_0. The servo targets at physics step m (applied during
[m·dt, (m+1)·dt)) are the board's interpolation θ(m·dt) (``engine.motion.interpolate``).
"""

from __future__ import annotations

import logging
import os
import threading
from functools import cached_property
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from mujoco.batch import Batch

from engine.budgets import check_simulation_budget
from engine.dynamics.falls import FloorGeometry
from engine.dynamics.sim_settings import SimSettings
from engine.errors import MotionError, SimulationError
from engine.kinematics.placement import initial_trunk_pose
from engine.motion import Motion, interpolate

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot

log = logging.getLogger(__name__)

STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION  # full physics + warmstart + inputs


class DynamicModel:
    """One robot's simulation model with its settings; holds the reusable MuJoCo batches.

    Thread-safe: calls that use its batches hold the model's lock (one run at a time; each run
    already uses all cores, one lane per core).
    """

    def __init__(self, robot: Robot, settings: SimSettings | None = None) -> None:
        self.robot = robot
        self.settings = settings or SimSettings()
        self.mj_model: mujoco.MjModel = robot.mj_model
        self.timestep = float(self.mj_model.opt.timestep)
        ratio = self.settings.sample_dt / self.timestep
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise SimulationError(
                f"sample_dt {self.settings.sample_dt} s is not a multiple of the model's "
                f"timestep {self.timestep} s"
            )
        self.lock = threading.Lock()
        self._batches: dict[int, Batch] = {}
        self._records: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # slot → flat buffers
        self._initial: dict[tuple[bytes, str], np.ndarray] = {}  # keyframe 0 → state row

    @cached_property
    def geometry(self) -> FloorGeometry:
        """The collision boxes used by fall and contact detection."""
        return FloorGeometry.of(self.robot)

    @cached_property
    def nstate(self) -> int:
        """Length of one saved state row (mjSTATE_INTEGRATION)."""
        return int(mujoco.mj_stateSize(self.mj_model, STATE_SPEC))

    @cached_property
    def threads(self) -> int:
        """Simulation threads (lanes) a run uses: settings.nthread, or the usable cores if 0."""
        if self.settings.nthread:
            return int(self.settings.nthread)
        usable = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
        return len(usable) if usable else (os.cpu_count() or 1)

    def lane_batch(self, slot: int, nsim: int) -> Batch:
        """The single-threaded MuJoCo batch of lane ``slot`` with room for ``nsim`` simulations."""
        have = self._batches.get(slot)
        if have is None or have.nsim < nsim:
            have = Batch(self.mj_model, nsim, 1)
            self._batches[slot] = have
        return have

    def record_buffers(self, slot: int, n: int, nstep: int) -> dict[str, np.ndarray]:
        """Reused arrays for one rollout call's records: xpos (n, nstep, nbody, 3) [m], xquat.

        One set per ``slot`` (two per lane: one block is stepped while the last one is read),
        kept and grown, so records do not touch fresh memory at every block. Lock held.
        """
        nbody = self.mj_model.nbody
        size = n * nstep * nbody
        have = self._records.get(slot)
        if have is None or have[0].size < size * 3:
            have = (np.empty(size * 3), np.empty(size * 4))
            self._records[slot] = have
        shape = (n, nstep, nbody)
        return {
            "xpos": have[0][: size * 3].reshape(shape + (3,)),
            "xquat": have[1][: size * 4].reshape(shape + (4,)),
        }

    def check_motion(self, motion: Motion) -> None:
        """Raise MotionError unless ``motion`` is for this robot and its joints, finite."""
        if motion.robot != self.robot.name:
            raise MotionError(
                f"motion {motion.name!r} is for robot {motion.robot!r}, the model is "
                f"{self.robot.name!r}"
            )
        if tuple(motion.joints) != tuple(self.robot.joints.names):
            raise MotionError(
                f"motion {motion.name!r} joints {list(motion.joints)} differ from robot "
                f"{self.robot.name}'s {list(self.robot.joints.names)}"
            )
        if not (np.all(np.isfinite(motion.theta)) and np.all(np.isfinite(motion.tau))):
            raise MotionError(f"motion {motion.name!r} has non-finite angles or intervals")
        if np.any(motion.tau <= 0):
            k = int(np.argmax(motion.tau <= 0))
            raise MotionError(f"motion {motion.name!r}: tau[{k}] = {motion.tau[k]} s must be > 0")

    def initial_trunk_pose(self, motion: Motion) -> np.ndarray:
        """T_world_trunk (4, 4) [m] of the robot at rest in keyframe 0 on its first support."""
        return initial_trunk_pose(self.robot, motion.theta[0], motion.support[0])

    def initial_trunk_height(self, motion: Motion) -> float:
        """Height of the trunk origin at rest in keyframe 0 [m] (the fall criterion's base)."""
        return float(self.cached_initial_state(motion)[1 + 2])  # state row: time, then qpos

    def initial_state(self, motion: Motion) -> np.ndarray:
        """The state row (nstate,) of the robot at rest in keyframe 0, soles on the floor."""
        self.check_motion(motion)
        return self.cached_initial_state(motion).copy()

    def cached_initial_state(self, motion: Motion) -> np.ndarray:
        """``initial_state`` without the checks, read-only, cached by keyframe 0 and support."""
        key = (motion.theta[0].tobytes(), motion.support[0])
        row = self._initial.get(key)
        if row is None:
            if len(self._initial) > 64:
                self._initial.clear()
            row = self._initial_row(motion)
            row.setflags(write=False)
            self._initial[key] = row
        return row

    def _initial_row(self, motion: Motion) -> np.ndarray:
        T = self.initial_trunk_pose(motion)
        data = mujoco.MjData(self.mj_model)
        data.qpos[:3] = T[:3, 3]
        mujoco.mju_mat2Quat(data.qpos[3:7], T[:3, :3].reshape(9))
        data.qpos[self.robot.mj_qpos_adr] = motion.theta[0]
        data.ctrl[:] = motion.theta[0][self.robot.mj_ctrl_joint]  # every actuator: its joint
        row = np.empty(self.nstate)
        mujoco.mj_getState(self.mj_model, data, row, STATE_SPEC)
        return row

    def controls(self, motion: Motion, nstep: int) -> np.ndarray:
        """Servo targets (nstep, nu) [rad] for physics steps 0…nstep−1, in actuator order."""
        q = interpolate(motion, np.arange(nstep) * self.timestep)  # (nstep, J)
        if self._identity_actuators:
            return q
        return q[:, self.robot.mj_ctrl_joint]  # (model options may add actuators per joint)

    @cached_property
    def _identity_actuators(self) -> bool:
        ids = self.robot.mj_actuator_ids
        return self.mj_model.nu == len(ids) and np.array_equal(ids, np.arange(len(ids)))

    def steps_of(self, times: np.ndarray) -> np.ndarray:
        """Physics step index (N,) of each sample time (N,) [s]; they must lie on the step grid."""
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)):
            raise SimulationError(f"sample times must be a finite (N,) array, got {t.shape}")
        steps = np.round(t / self.timestep).astype(np.int64)
        off = np.abs(steps * self.timestep - t)
        if np.any(off > 1e-9) or np.any(np.diff(steps) <= 0) or steps[0] < 0:
            i = int(np.argmax(off > 1e-9)) if np.any(off > 1e-9) else 0
            raise SimulationError(
                f"sample times must be increasing, >= 0 and multiples of the timestep "
                f"{self.timestep} s; t[{i}] = {t[i]!r}"
            )
        return steps

    def sample_times(self, duration: float) -> np.ndarray:
        """The default grid (N,) [s]: 0, sample_dt, …, and the end time rounded to a step."""
        if not (np.isfinite(duration) and duration > 0):
            raise SimulationError(f"duration must be > 0 s, got {duration!r}")
        n = round(self.settings.sample_dt / self.timestep)
        last = round(duration / self.timestep)
        check_simulation_budget(self.mj_model, 1, last + 1, last // n + 2, keep=False)
        steps = np.arange(0, last + 1, n)
        if steps[-1] != last:
            steps = np.append(steps, last)
        return steps * self.timestep
