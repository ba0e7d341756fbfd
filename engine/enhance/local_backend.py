"""The local backend: batches on this machine's cores through the engine's dynamic model."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from engine.dynamics import (
    DynamicModel,
    Evaluation,
    Nominal,
    Rollout,
    SimSettings,
    record_nominal,
    simulate_norm,
)
from engine.enhance.backend import SimBatch
from engine.motion import Motion

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot


class LocalBackend:
    """MuJoCo's native multi-threaded batched rollout (``engine.dynamics``), GIL released.

    ``threads`` overrides the batch's ``sim.nthread`` (e.g. 1 inside a distributed worker that
    runs one chunk per core); results do not depend on it.
    """

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads
        self._models: dict[tuple[int, SimSettings], DynamicModel] = {}

    def model(self, robot: Robot, sim: SimSettings) -> DynamicModel:
        """The cached dynamic model of ``robot`` with settings ``sim`` (threads overridden)."""
        if self.threads is not None:
            sim = dataclasses.replace(sim, nthread=self.threads)
        key = (id(robot.mj_model), sim)
        if key not in self._models:
            self._models[key] = DynamicModel(robot, sim)
        return self._models[key]

    def evaluate(self, robot: Robot, batch: SimBatch) -> Evaluation:
        """See Backend.evaluate."""
        return simulate_norm(
            self.model(robot, batch.sim),
            list(batch.motions),
            batch.reference,
            batch.weights,
            with_residuals=batch.with_residuals,
            prefix=batch.prefix,
        )

    def record_nominal(
        self, robot: Robot, motion: Motion, times: np.ndarray, sim: SimSettings
    ) -> tuple[Rollout, Nominal]:
        """See Backend.record_nominal."""
        return record_nominal(self.model(robot, sim), motion, times)
