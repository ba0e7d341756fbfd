"""The paper's method: Polak–Ribière (PR+) nonlinear conjugate gradient inside D.

.. math::
    \\beta_n = \\max\\Big(0, \\frac{\\nabla\\chi_n^T(\\nabla\\chi_n - \\nabla\\chi_{n-1})}
        {\\nabla\\chi_{n-1}^T \\nabla\\chi_{n-1}}\\Big), \\quad
    \\Lambda_n = -\\nabla\\chi_n + \\beta_n \\Lambda_{n-1}, \\quad
    z_{n+1} = P(z_n + \\alpha_n \\Lambda_n), \\ \\alpha_n = \\arg\\min_\\alpha \\chi

with the first direction and every restart the steepest descent (β < 0, or Λ not a descent
direction, or a line search along Λ that finds nothing lower).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.evaluator import Budget, Evaluator, Point
from engine.enhance.gradient import fd_gradient
from engine.enhance.linesearch import line_search
from engine.enhance.result import Status
from engine.enhance.space import DecisionSpace
from engine.enhance.state import CGState


@dataclass(frozen=True, eq=False)
class Step:
    """One iteration's outcome: the new point (None if stopped), gradient norm, step length;
    ``settled``: False where a small improvement says nothing about convergence (a step of an
    updated, not differenced, Jacobian: the run then goes on, re-differenced)."""

    point: Point | None
    grad_norm: float
    step: float
    status: Status | None = None
    settled: bool = True


class ConjugateGradient:
    """PR+ conjugate gradient; call ``step(point)`` once per iteration."""

    def __init__(self, evaluate: Evaluator, space: DecisionSpace, settings: EnhanceSettings):
        self.evaluate, self.space, self.settings = evaluate, space, settings
        self.g_prev: np.ndarray | None = None
        self.d_prev: np.ndarray | None = None
        self.alpha_prev: float | None = None

    def state(self) -> CGState:
        """The memory carried to the next iteration (previous gradient, direction, step)."""
        return CGState(self.g_prev, self.d_prev, self.alpha_prev)

    def restore(self, state: CGState) -> None:
        """Continue from a saved :meth:`state`."""
        self.g_prev, self.d_prev, self.alpha_prev = state.g_prev, state.d_prev, state.alpha_prev

    def step(self, point: Point, budget: Budget) -> Step:
        """One PR+ iteration from ``point``: gradient, direction, line search."""
        fd = fd_gradient(self.evaluate, self.space, point, budget)
        if np.all(fd.dropped):
            return Step(None, 0.0, 0.0, Status.ALL_DROPPED)
        g = self._projected(point.z, fd.grad, fd.dropped)
        gn = float(np.linalg.norm(g))
        if gn <= self.settings.gtol:
            return Step(None, gn, 0.0, Status.GRADIENT_SMALL)
        d = self._direction(g)
        found = self._search(point, d, g, budget)
        if found is None and not np.allclose(d, -g):
            d = -g
            found = self._search(point, d, g, budget)
        if found is None:
            self.g_prev = self.d_prev = None
            return Step(None, gn, 0.0, Status.NO_DESCENT)
        new, alpha = found
        self.g_prev, self.d_prev, self.alpha_prev = g, d, alpha
        return Step(new, gn, float(np.linalg.norm(new.z - point.z)))

    def _projected(self, z: np.ndarray, grad: np.ndarray, dropped: np.ndarray) -> np.ndarray:
        """The gradient on the tangent space of the active bounds, fixed duration and drops."""
        blocked = dropped | ~self.space.free_directions(z, -grad)
        N = self.space.tangent(blocked)
        return N @ (N.T @ grad)

    def _direction(self, g: np.ndarray) -> np.ndarray:
        if self.g_prev is None or self.d_prev is None:
            return -g
        beta = float(g @ (g - self.g_prev) / (self.g_prev @ self.g_prev))
        if beta <= 0.0:
            return -g
        d = -g + beta * self.d_prev
        return d if d @ g < 0 else -g

    def _search(self, point: Point, d: np.ndarray, g: np.ndarray, budget: Budget):
        alpha0 = self.settings.initial_step / float(np.max(np.abs(d)))
        if self.alpha_prev is not None and self.g_prev is not None and self.d_prev is not None:
            ratio = (self.g_prev @ self.d_prev) / (g @ d)
            if np.isfinite(ratio) and ratio > 0:
                alpha0 = min(alpha0 * 4.0, self.alpha_prev * float(ratio))
        return line_search(
            self.evaluate, self.space, point, d, alpha0, budget, self.settings.line_search_points
        )
