"""The dynamics preview's content: the current motion measured by the engine, for display.

``simulate_motion`` calls the engine's ``measure_motion`` (one batched simulation, scored as the
enhancer scores it); the studio's one preview service (studio/preview_service.py) runs it off the
GUI threads. Only display concerns live here: which document version a result belongs to, the
time lookup for the playhead, the wall time.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from engine.measure import Measurement, MeasureSettings, MeasureSpec, measure_motion
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.dynamics import DynamicModel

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
        (χ, feet, fall, per-segment errors, poses on the grid); wall_s: wall time [s];
        simulated: ``"program"`` or ``"drawn"`` (what of the document was played);
        as_exported: the export format it was played as (None: as designed);
        stale: the reasons the document's program was stale and not used (() if it was not).
    """

    version: int
    motion: Motion
    drawn: Motion
    measurement: Measurement
    wall_s: float
    simulated: str = "drawn"
    as_exported: str | None = None
    stale: tuple[str, ...] = ()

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
    model: DynamicModel,
    drawn: Motion,
    played: Motion | None = None,
    version: int = 0,
    spec: MeasureSpec = MeasureSettings(),  # noqa: B008 - frozen, immutable default
) -> Simulated:
    """Measure ``played`` (default ``drawn``) against ``drawn`` with the engine (one rollout),
    on ``spec``'s grid and weights."""
    t0 = time.perf_counter()
    m = measure_motion(model, drawn, played, spec)
    return Simulated(
        version, drawn if played is None else played, drawn, m, time.perf_counter() - t0
    )
