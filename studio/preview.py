"""The dynamics preview: the current motion measured by the engine off the GUI threads.

One background thread calls the engine's ``measure_motion`` (one batched simulation, scored as the
enhancer scores it) once per request (MuJoCo's rollout releases the GIL); requests coalesce (only
the latest motion is simulated) and, in auto mode, are debounced so a slider drag does not start
a simulation per step. Only display concerns live here: which document version a result belongs
to, the time lookup for the playhead, the wall time.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.errors import StudioError
from engine.measure import Measurement, measure_model, measure_motion
from engine.motion import Motion
from engine.robot import Robot

log = logging.getLogger(__name__)

DEBOUNCE_S = 0.4  # [s] quiet time after the last edit before an automatic re-simulation


@dataclass(frozen=True, eq=False)
class Simulated:
    """One measured simulation, for display.

    The measure's world frame is the studio's display frame (both stand keyframe 0 of the drawn
    motion on the floor by ``initial_trunk_pose``), so the poses are drawn as measured.

    Attributes:
        version: the session version that was simulated; motion: the motion simulated (played);
        drawn: the motion it was measured against; measurement: the engine's measure
        (χ, feet, fall, per-segment errors, poses on the grid); wall_s: wall time [s].
    """

    version: int
    motion: Motion
    drawn: Motion
    measurement: Measurement
    wall_s: float

    @property
    def times(self) -> np.ndarray:
        """The grid (N,) [s], 0…T_drawn + settle_time."""
        return self.measurement.times

    @property
    def Ts_ref(self) -> np.ndarray:
        """Γ_Kin of the drawn motion (N, J+1, 4, 4) [m]."""
        return self.measurement.Ts_ref

    @property
    def Ts_dyn(self) -> np.ndarray:
        """The simulated poses (N, J+1, 4, 4) [m]."""
        return self.measurement.Ts_dyn

    @property
    def chi(self) -> float:
        """χ against the drawn motion (the enhancer's)."""
        return self.measurement.chi

    @property
    def fell(self) -> bool:
        """Whether the robot fell."""
        return self.measurement.fell

    @property
    def fall_time(self) -> float | None:
        """When it fell [s] (None if it stood)."""
        return self.measurement.fall_time

    @property
    def fall_reason(self) -> str:
        """Why it fell ("" if it stood)."""
        return self.measurement.fall_reason

    def index_at(self, t: float) -> int:
        """The grid index nearest time t [s]."""
        return self.measurement.index_at(t)

    def segment_error(self, t: float) -> np.ndarray:
        """Per-segment position error |p_dyn − p_ref| (J+1,) [m] at time t [s]."""
        return self.measurement.segment_error[self.index_at(t)]


def simulate_motion(
    model, drawn: Motion, played: Motion | None = None, version: int = 0
) -> Simulated:
    """Measure ``played`` (default ``drawn``) against ``drawn`` with the engine (one rollout)."""
    t0 = time.perf_counter()
    m = measure_motion(model, drawn, played)
    return Simulated(
        version, drawn if played is None else played, drawn, m, time.perf_counter() - t0
    )


class DynamicsPreview:
    """Background simulation of the session's motion; ``result`` is the latest one done."""

    def __init__(self, robot: Robot, on_done: Callable[[], None]) -> None:
        self.robot = robot
        self._on_done = on_done
        self._cond = threading.Condition()
        # (version, motion, drawn or None, not before [monotonic s])
        self._pending: tuple[int, Motion, Motion | None, float] | None = None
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

    def request(
        self, version: int, motion: Motion, delay_s: float = 0.0, drawn: Motion | None = None
    ) -> None:
        """Simulate ``motion`` (session ``version``) after ``delay_s`` [s], measured against
        ``drawn`` (default: itself); replaces a request still waiting."""
        with self._cond:
            self._pending = (version, motion, drawn, time.monotonic() + delay_s)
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

    def _next(self) -> tuple[int, Motion, Motion | None] | None:
        with self._cond:
            while not self._stop:
                if self._pending is not None:
                    left = self._pending[3] - time.monotonic()
                    if left <= 0:
                        version, motion, drawn, _ = self._pending
                        self._pending, self._busy = None, True
                        return version, motion, drawn
                    self._cond.wait(left)
                else:
                    self._cond.wait()
            return None

    def _run(self) -> None:
        while (job := self._next()) is not None:
            version, motion, drawn = job
            try:
                if self._model is None:
                    self._model = measure_model(self.robot)  # one model per preview
                if drawn is None:
                    result = simulate_motion(self._model, motion, version=version)
                else:
                    result = simulate_motion(self._model, drawn, motion, version)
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
