"""The enhancer's evaluator on the dynamic model: scaled vectors → motions → batched simulations.

Every motion is scored against one fixed reference: Γ_Kin of the motion as authored, on the grid
0…T₀ + settle_time (the reference holds the final pose after T₀), so the robot must reach and
keep what was drawn. Finite-difference probes start from the current iterate's saved states
(prefix reuse, method.md §6.2); the iterate is recorded once, when its first gradient is needed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from engine.dynamics import Nominal, Rollout, SimSettings
from engine.enhance.backend import Backend, SimBatch
from engine.enhance.evaluator import Point
from engine.enhance.space import DecisionSpace
from engine.kinematics.reference import Reference
from engine.motion import Motion
from engine.norm.pq import PQReference, chi_of_residuals, residuals_pq
from engine.norm.weights import Weights

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot


class SimulationEvaluator:
    """Evaluates batches of decision vectors through a simulation backend (see Evaluator)."""

    def __init__(
        self,
        robot: Robot,
        space: DecisionSpace,
        backend: Backend,
        reference: Reference,
        weights: Weights,
        sim: SimSettings,
        prefix_reuse: bool = True,
        transform: Callable[[Motion], Motion] | None = None,
    ) -> None:
        self.robot, self.space, self.backend = robot, space, backend
        self.reference, self.weights, self.sim = reference, weights, sim
        self.prefix_reuse = prefix_reuse
        self.transform = transform  # motion → motion actually simulated (export quantisation)
        self.simulations = 0
        self.simulated_steps = 0
        self._nominal: tuple[bytes, Nominal] | None = None
        self._pq: PQReference | None = (
            None  # the reference as positions/quaternions, made on first use
        )

    def motion(self, z: np.ndarray) -> Motion:
        """The motion simulated for z (n,)."""
        m = self.space.motion(z)
        return self.transform(m) if self.transform is not None else m

    def __call__(
        self, zs: np.ndarray, base: Point | None = None, probes: bool = False
    ) -> list[Point]:
        """Simulate the motions of zs (B, n) as one batch; see Evaluator."""
        if not probes and len(zs) == 1 and self.prefix_reuse:
            return [self._recorded(zs[0])]  # a lone candidate: keep its states right away
        prefix = None
        if probes and self.prefix_reuse and base is not None:
            prefix = self.nominal(base.z)
        batch = SimBatch(
            tuple(self.motion(z) for z in zs), self.reference, self.weights, self.sim, prefix
        )
        ev = self.backend.evaluate(self.robot, batch)
        residuals = ev.residuals if ev.residuals is not None else [None] * len(zs)
        self.simulations += len(zs)
        self.simulated_steps += int(np.sum(ev.steps))
        return [
            Point(z.copy(), np.inf if f else float(c), bool(f), r)
            for z, c, f, r in zip(zs, ev.chi, ev.fell, residuals, strict=True)
        ]

    def _recorded(self, z: np.ndarray) -> Point:
        """Simulate z alone with its states kept; scored exactly as simulate_norm scores it."""
        if self._pq is None:
            self._pq = PQReference.of(self.reference, self.weights)
        rollout, nom = self._record(z)
        r = residuals_pq(self._pq, rollout.positions, rollout.quaternions).reshape(1, -1)
        fell = bool(rollout.fell[0])
        chi = np.inf if fell else float(chi_of_residuals(r)[0])
        return Point(np.array(z, dtype=float), chi, fell, r[0])

    def _record(self, z: np.ndarray) -> tuple[Rollout, Nominal]:
        rollout, nom = self.backend.record_nominal(
            self.robot, self.motion(z), self.reference.times, self.sim
        )
        self.simulations += 1
        self.simulated_steps += int(np.sum(rollout.steps))
        self._nominal = (np.asarray(z, dtype=float).tobytes(), nom)
        return rollout, nom

    def nominal(self, z: np.ndarray) -> Nominal:
        """The Nominal (saved states) of z, simulated once and cached for the latest z."""
        key = np.asarray(z, dtype=float).tobytes()
        if self._nominal is not None and self._nominal[0] == key:
            return self._nominal[1]
        return self._record(z)[1]
