"""The dynamics preview: the current motion simulated in MuJoCo off the GUI threads.

One background thread calls the engine's batched ``simulate`` once per request (MuJoCo's rollout
releases the GIL); requests coalesce (only the latest motion is simulated) and, in auto mode, are
debounced so a slider drag does not start a simulation per step.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.errors import StudioError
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


class DynamicsPreview:
    """Background simulation of the session's motion; ``result`` is the latest one done."""

    def __init__(self, robot: Robot, on_done: Callable[[], None]) -> None:
        self.robot = robot
        self._on_done = on_done
        self._cond = threading.Condition()
        self._pending: tuple[int, Motion, float] | None = None  # (version, motion, not before)
        self._result: Simulated | None = None
        self._error = ""
        self._busy = False
        self._stop = False
        self._model = None
        self._thread = threading.Thread(target=self._run, name="studio-dynamics", daemon=True)
        self._thread.start()

    @property
    def result(self) -> Simulated | None:
        """The latest finished simulation (or None)."""
        return self._result

    @property
    def error(self) -> str:
        """Why the last simulation failed ("" if it did not)."""
        return self._error

    @property
    def busy(self) -> bool:
        """Whether a simulation is running or waiting."""
        with self._cond:
            return self._busy or self._pending is not None

    def request(self, version: int, motion: Motion, delay_s: float = 0.0) -> None:
        """Simulate ``motion`` (session ``version``) after ``delay_s`` [s]; replaces one waiting."""
        with self._cond:
            self._pending = (version, motion, time.monotonic() + delay_s)
            self._cond.notify_all()

    def wait(self, version: int, timeout_s: float = 30.0) -> Simulated | None:
        """Block until a simulation of ``version`` or later is done; None on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._result is None or self._result.version < version:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._result

    def stop(self) -> None:
        """End the background thread."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()

    def _next(self) -> tuple[int, Motion] | None:
        with self._cond:
            while not self._stop:
                if self._pending is not None:
                    left = self._pending[2] - time.monotonic()
                    if left <= 0:
                        version, motion, _ = self._pending
                        self._pending, self._busy = None, True
                        return version, motion
                    self._cond.wait(left)
                else:
                    self._cond.wait()
            return None

    def _run(self) -> None:
        while (job := self._next()) is not None:
            version, motion = job
            try:
                if self._model is None:
                    from engine.dynamics import DynamicModel

                    self._model = DynamicModel(self.robot)
                result = simulate_motion(self.robot, self._model, motion, version)
                error = ""
            except StudioError as e:
                log.info("dynamics preview refused: %s", e)
                result, error = None, str(e)
            with self._cond:
                if result is not None:
                    self._result = result
                self._error, self._busy = error, False
                self._cond.notify_all()
            self._on_done()
