"""The enhancer's evaluator on the dynamic model: scaled vectors → motions → batched simulations.

Finite-difference probes of a component of phase k start from the nominal's saved state at
t_{k−1} (prefix reuse, method.md §6.2); candidates keep their states for the next gradient.
"""

from __future__ import annotations

import numpy as np

from engine.enhance.backend import Backend, SimRequest
from engine.enhance.evaluate import Point
from engine.enhance.space import DecisionSpace
from engine.motion import Motion


def first_changed_phase(a: Motion, b: Motion) -> int:
    """The first phase k (1…K) whose keyframe or interval differs between a and b (K+1: none)."""
    K = a.n_phases
    rows = np.flatnonzero(np.any(a.theta[1:] != b.theta[1:], axis=1))
    taus = np.flatnonzero(a.tau != b.tau)
    k_theta = int(rows[0]) + 1 if rows.size else K + 1
    k_tau = int(taus[0]) + 1 if taus.size else K + 1
    return min(k_theta, k_tau)


class SimulationEvaluator:
    """Evaluates batches of decision vectors through a simulation backend (see Evaluator)."""

    def __init__(
        self,
        robot,
        space: DecisionSpace,
        backend: Backend,
        weights,
        prefix_reuse: bool = True,
        transform=None,
    ) -> None:
        self.robot, self.space, self.backend, self.weights = robot, space, backend, weights
        self.prefix_reuse = prefix_reuse
        self.transform = transform  # motion → motion actually simulated (export quantisation)
        self.simulations = 0
        self.simulated_steps = 0
        self.n_residuals: int | None = None

    def motion(self, z: np.ndarray) -> Motion:
        """The motion simulated for z (n,)."""
        m = self.space.motion(z)
        return self.transform(m) if self.transform is not None else m

    def __call__(self, zs: np.ndarray, base: Point | None = None, probes: bool = False):
        """Simulate the motions of zs (B, n) as one batch; see Evaluator."""
        motions = [self.motion(z) for z in zs]
        starts = [None] * len(motions)
        if probes and self.prefix_reuse and base is not None and base.context:
            nominal = self.motion(base.z)
            for i, m in enumerate(motions):
                k = first_changed_phase(nominal, m)
                if 2 <= k <= m.n_phases:
                    starts[i] = base.context[k - 1]
        requests = [
            SimRequest(m, s, save_states=not probes) for m, s in zip(motions, starts, strict=True)
        ]
        outs = self.backend.simulate(self.robot, requests, self.weights)
        self.simulations += len(outs)
        self.simulated_steps += sum(o.steps for o in outs)
        width = 6 * len(self.robot.segment_names)  # residuals per sample
        points = []
        for z, o in zip(zs, outs, strict=True):
            r = np.ravel(o.residuals)
            if o.first_sample:  # the unchanged prefix is the nominal's
                r = np.concatenate([base.residuals[: o.first_sample * width], r])
            chi = np.inf if o.fell else o.chi
            points.append(Point(z.copy(), chi, o.fell, self._aligned(r), o.saved))
        return points

    def _aligned(self, r: np.ndarray) -> np.ndarray:
        """Residuals cut or zero-padded to the first evaluation's length m.

        With free intervals the sample count follows T; the Jacobian compares samples by index.
        """
        r = np.asarray(r, dtype=float).ravel()
        if self.n_residuals is None:
            self.n_residuals = r.shape[0]
        m = self.n_residuals
        if r.shape[0] == m:
            return r
        out = np.zeros(m)
        out[: min(m, r.shape[0])] = r[:m]
        return out
