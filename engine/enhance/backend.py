"""The executor of simulation batches: a plain, serialisable batch in, one Evaluation out.

A ``SimBatch`` is a list of motions, the fixed reference Γ_Kin they are scored against, the
norm's weights, the dynamic model's settings and optionally a ``Nominal`` (a simulated motion
with saved states) to start the variants from (prefix reuse). Every part is a frozen dataclass
of numpy arrays, so it pickles. A backend must return what ``engine.dynamics.simulate_norm``
returns for the batch on this machine — each simulation is independent and deterministic, so a
distributed backend may split ``motions`` into chunks (``SimBatch.split``), simulate them
elsewhere and join the parts with ``concat_evaluations``: the result is identical, bit for bit.
A distributed ``evaluate`` is then, in outline::

    parts = [remote(lambda b: LocalBackend(threads=1).evaluate(robot, b), b)
             for b in batch.split(24)]
    return concat_evaluations(gather(parts))

and ``record_nominal`` (one simulation per iteration) may simply run locally.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from engine.dynamics import Evaluation, Nominal, Rollout, SimSettings
from engine.kinematics.reference import Reference
from engine.motion import Motion
from engine.norm import Weights

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot


@dataclass(frozen=True, eq=False)
class SimBatch:
    """B simulations to run and score.

    Attributes:
        motions: the B motions (variants of one motion, same robot).
        reference: the fixed Γ_Kin they are scored against (times (N,) [s], poses).
        weights: W of the norm χ.
        sim: the dynamic model's settings (sample grid, fall criteria, threads).
        prefix: a nominal on ``reference.times`` to start the variants from, or None.
        with_residuals: also return each residual vector (Σ r² = χ²).
    """

    motions: tuple[Motion, ...]
    reference: Reference
    weights: Weights
    sim: SimSettings
    prefix: Nominal | None = None
    with_residuals: bool = True

    def split(self, size: int) -> list[SimBatch]:
        """The batch in chunks of at most ``size`` motions (same reference, weights, prefix)."""
        n = len(self.motions)
        return [
            dataclasses.replace(self, motions=self.motions[i : i + size]) for i in range(0, n, size)
        ]


class Backend(Protocol):
    """Runs batches of simulations of one robot."""

    def evaluate(self, robot: Robot, batch: SimBatch) -> Evaluation:
        """χ, falls and residuals of every motion of ``batch``, in order (simulate_norm's)."""
        ...

    def record_nominal(
        self, robot: Robot, motion: Motion, times: np.ndarray, sim: SimSettings
    ) -> tuple[Rollout, Nominal]:
        """Simulate ``motion`` once on ``times`` (N,) [s] keeping its states: (Rollout, Nominal)."""
        ...


def concat_evaluations(parts: Sequence[Evaluation]) -> Evaluation:
    """One Evaluation of the parts' simulations, in order (the inverse of SimBatch.split)."""
    if len(parts) == 1:
        return parts[0]
    res = [p.residuals for p in parts if p.residuals is not None]
    return Evaluation(
        chi=np.concatenate([p.chi for p in parts]),
        fell=np.concatenate([p.fell for p in parts]),
        fall_time=np.concatenate([p.fall_time for p in parts]),
        fall_reason=tuple(r for p in parts for r in p.fall_reason),
        residuals=np.concatenate(res) if len(res) == len(parts) else None,
        final_Ts_world_segment=np.concatenate([p.final_Ts_world_segment for p in parts]),
        steps=np.concatenate([p.steps for p in parts]),
    )
