"""Levenberg–Marquardt on the residual vector r(z) with Σ r² = χ² (method.md §6.3).

.. math::
    (J^T J + \\mu \\bar{\\lambda} I)\\, \\delta = -J^T r, \\qquad
    \\bar{\\lambda} = \\operatorname{tr}(J^T J) / d

J comes from the same batched finite-difference simulations as the gradient, or (setting
``jacobian="broyden"``) from Broyden updates between them (engine/enhance/broyden.py). Each
iteration tries several damping values μ as one batch and keeps the lowest χ that does not
fall; μ follows the winner (smaller after a success at the smallest, larger when nothing was lower).
"""

from __future__ import annotations

import numpy as np

from engine.enhance.broyden import POOR_GAIN, JacobianModel
from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.evaluator import Budget, Evaluator, Point, run_batch
from engine.enhance.nlcg import Step
from engine.enhance.result import Status
from engine.enhance.space import DecisionSpace
from engine.enhance.state import LMState

ROUNDS = 3
MU_MIN, MU_MAX = 1e-9, 1e9


class LevenbergMarquardt:
    """Batched-damping Levenberg–Marquardt; call ``step(point)`` once per iteration."""

    def __init__(self, evaluate: Evaluator, space: DecisionSpace, settings: EnhanceSettings):
        self.evaluate, self.space, self.settings = evaluate, space, settings
        self.mu = max(settings.lm_damping, MU_MIN)
        self.model = JacobianModel(
            evaluate, space, settings.jacobian, settings.jacobian_refresh, settings.linearise
        )

    def state(self) -> LMState:
        """The memory carried to the next iteration (the damping μ, a Broyden model's record)."""
        memory = self.model.memory if self.model.kind == "broyden" else None
        return LMState(self.mu, memory, self.model.exact_next)

    def restore(self, state: LMState) -> None:
        """Continue from a saved :meth:`state` (a Broyden model is rebuilt on the next step)."""
        self.mu = float(state.mu)
        self.model.pending = state.jacobian
        self.model.exact_next = state.exact_next

    def step(self, point: Point, budget: Budget) -> Step:
        """One LM iteration from ``point``: Jacobian, damped Gauss–Newton steps, best of batch."""
        if point.residuals is None:
            raise TypeError("the lm method needs an evaluator that returns residuals")
        mu0 = self.mu
        J, dropped, fresh = self.model.get(point, budget)
        trusted = self.model.trusted  # may a small step stop the run
        if np.all(dropped):
            return Step(None, 0.0, 0.0, Status.ALL_DROPPED)
        r = point.residuals
        jr = J.T @ r
        grad = jr / max(point.chi, 1e-300)
        blocked = dropped | ~self.space.free_directions(point.z, -grad)
        N = self.space.tangent(blocked)
        if self.model.kind == "fd":
            Jw = J @ N
            gw = Jw.T @ r
            A = Jw.T @ Jw
        else:  # the Gram matrix is kept up to date: no (m, n) products per iteration
            assert self.model.gram is not None
            gw = N.T @ jr
            A = N.T @ self.model.gram @ N
        gn = float(np.linalg.norm(gw)) / max(point.chi, 1e-300)
        if gn <= self.settings.gtol:
            return Step(None, gn, 0.0, Status.GRADIENT_SMALL)
        lam = max(float(np.trace(A)) / max(A.shape[0], 1), 1e-300)
        k = self.settings.line_search_points
        for _ in range(ROUNDS):
            mus = self.mu * 10.0 ** (np.arange(k) - (k - 1) // 2)
            zs = [self._trial(point.z, N, A, gw, mu * lam) for mu in mus]
            pts = run_batch(self.evaluate, budget, np.array(zs), point)
            ok = [(p.chi, i) for i, p in enumerate(pts) if not p.fell and p.chi < point.chi]
            i = min(ok)[1] if ok else -1
            gain = self.model.predicted_gain(point, pts[i], jr) if ok and not fresh else 1.0
            self.model.observe(point, pts, i)
            if ok:
                self.mu = float(np.clip(mus[i] * (0.3 if i == 0 else 1.0), MU_MIN, MU_MAX))
                best = pts[i]
                small = (point.chi - best.chi) < self.settings.ftol * max(point.chi, 1e-300)
                if gain < POOR_GAIN or (small and not trusted):
                    self.model.invalidate(exact=small and fresh)  # re-difference before a stop
                return Step(best, gn, float(np.linalg.norm(best.z - point.z)), None, trusted)
            self.mu = float(np.clip(mus[-1] * 10.0, MU_MIN, MU_MAX))
        if not trusted:  # an updated or linearised model found nothing: difference, retry
            self.mu = mu0
            self.model.invalidate(exact=fresh)
            return self.step(point, budget)
        return Step(None, gn, 0.0, Status.NO_DESCENT)

    def _trial(self, z, N, A, gw, damping) -> np.ndarray:
        dw = np.linalg.solve(A + damping * np.eye(A.shape[0]), -gw)
        return self.space.project(z + N @ dw)
