"""Settings of the dynamic model: sample grid, blocks, batching, threads and the fall criteria."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.budgets import CHUNK_MAX, THREADS_MAX
from engine.errors import SimulationError


@dataclass(frozen=True)
class FallCriteria:
    """When the simulated robot counts as fallen (checked at every sample).

    Attributes:
        min_trunk_height: the trunk origin below this fraction of its initial height [1].
        max_tilt_deg: the trunk's z axis tilted more than this from the world's z axis [deg].
        touch_height: a segment whose collision box comes this close to the floor touches it [m];
            any segment other than a foot touching the floor is a fall.
    """

    min_trunk_height: float = 0.6
    max_tilt_deg: float = 45.0
    touch_height: float = 0.001

    def __post_init__(self) -> None:
        if not 0.0 < self.min_trunk_height < 1.0:
            raise SimulationError(
                f"min_trunk_height must be a fraction in (0, 1), got {self.min_trunk_height!r}"
            )
        if not 0.0 < self.max_tilt_deg <= 180.0:
            raise SimulationError(f"max_tilt_deg must be in (0, 180], got {self.max_tilt_deg!r}")
        if not (np.isfinite(self.touch_height) and self.touch_height >= 0.0):
            raise SimulationError(f"touch_height must be >= 0 m, got {self.touch_height!r}")


@dataclass(frozen=True)
class SimSettings:
    """How motions are simulated.

    Attributes:
        sample_dt: spacing of the sample grid on which poses are recorded [s] (a multiple of the
            model's timestep; the motion's end time is always a sample).
        block_steps: physics steps per batched rollout call; the saved states for prefix reuse
            sit at block boundaries and at the keyframe times; a fall found in one block stops
            its simulation from the next block but one (``engine.dynamics.lanes``).
        save_steps: physics steps between the states a nominal saves for prefix reuse, besides
            those just after every keyframe time.
        chunk: simulations per run (bounds memory: poses are reduced chunk by chunk).
        nthread: simulation threads (lanes), 0 = all cores.
        stop_on_fall: stop simulating a fallen robot; its later samples repeat the fall pose.
        falls: the fall criteria.
    """

    sample_dt: float = 0.02
    block_steps: int = 100
    save_steps: int = 50
    chunk: int = 256
    nthread: int = 0
    stop_on_fall: bool = True
    falls: FallCriteria = field(default_factory=FallCriteria)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.sample_dt) and self.sample_dt > 0.0):
            raise SimulationError(f"sample_dt must be > 0 s, got {self.sample_dt!r}")
        for name in ("block_steps", "save_steps", "chunk"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 1:
                raise SimulationError(f"{name} must be an integer >= 1, got {value!r}")
        if not isinstance(self.nthread, int | np.integer) or self.nthread < 0:
            raise SimulationError(f"nthread must be an integer >= 0, got {self.nthread!r}")
        if self.nthread > THREADS_MAX or self.chunk > CHUNK_MAX:
            raise SimulationError(
                f"nthread must be in [0, {THREADS_MAX}] and chunk in [1, {CHUNK_MAX}] "
                f"(engine/budgets.py), got nthread {self.nthread!r}, chunk {self.chunk!r}"
            )
