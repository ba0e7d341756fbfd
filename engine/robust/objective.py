"""The robust objective: one decision vector scored on N perturbed models drawn once per job.

For a decision vector z with χ_i(z) on model i (i = 1…N, the same N models for every iterate:
common random numbers) the enhancer minimises

.. math::
    f(z) = \\bar\\chi + \\lambda\\,\\sigma, \\qquad
    \\bar\\chi = \\tfrac1N \\sum_i \\chi_i, \\quad
    \\sigma = \\sqrt{\\tfrac1N \\sum_i (\\chi_i - \\bar\\chi)^2}

(λ = ``robust_lambda``, 0 by default: the mean χ), and z is outside D — a fall — when the robot
falls in *any* model (the paper's fall rule applied per model). Levenberg–Marquardt needs a
residual vector with Σ r² = f²: the models' residual vectors r_i (Σ r_i² = χ_i²) are stacked,
each scaled by √(f·a_i/χ_i) with a_i = ∂f/∂χ_i = 1/N + λ(χ_i − χ̄)/(Nσ), so that

.. math::
    \\sum_i \\frac{f a_i}{\\chi_i} \\lVert r_i \\rVert^2 = f \\sum_i a_i \\chi_i = f^2

and, with the scales frozen at the iterate (finite-difference probes are scaled with their base
point's scales), the Gauss–Newton gradient Jᵀr is exactly f·∇f. (With λ > 0 a model far below
the mean would get a_i < 0; its scale is then 0 and the residual vector an approximation.)
N = 1 and λ = 0 give every scale exactly 1: the nominal enhancer's points, bit for bit.

Each model has its own ``SimulationEvaluator``, so prefix reuse works per model: a gradient
costs N × (J·K + K + 1) simulations, each model's probes starting from its own saved states.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.evaluator import Point
from engine.enhance.problem import SimulationEvaluator
from engine.errors import EnhanceError, RobustError
from engine.robot.perturb import perturbed_robot
from engine.robust.ranges import RobustRanges, draw, ranges_for

if TYPE_CHECKING:
    from engine.robot import Robot

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class RobustContext:
    """What a robust point keeps: χ per model (N,) and the residual scales (N,) used there."""

    chi: np.ndarray
    scales: np.ndarray
    inner: tuple[Point, ...]


def objective(chi: np.ndarray, lam: float) -> tuple[float, np.ndarray]:
    """f = mean + λ·std of χ (N,), and the residual scales (N,) with Σ s_i² χ_i² = f²."""
    n = chi.shape[0]
    if n == 1 and lam == 0.0:
        return float(chi[0]), np.ones(1)
    mean = float(np.mean(chi))
    sigma = float(np.std(chi))
    f = mean + lam * sigma
    a = np.full(n, 1.0 / n)
    if lam > 0.0 and sigma > 0.0:
        a = a + lam * (chi - mean) / (n * sigma)
    ratio = np.divide(f * np.maximum(a, 0.0), chi, out=np.zeros(n), where=chi > 0)
    return f, np.sqrt(ratio)


class RobustEvaluator:
    """The enhancer's Evaluator over N models' evaluators (see the module docstring)."""

    def __init__(self, evaluators: Sequence[SimulationEvaluator], lam: float = 0.0) -> None:
        if not evaluators:
            raise ValueError("RobustEvaluator needs at least one model")
        self.evaluators = tuple(evaluators)
        self.lam = float(lam)
        self.space = self.evaluators[0].space

    @property
    def simulations(self) -> int:
        """Simulations run so far, over all models."""
        return sum(e.simulations for e in self.evaluators)

    @property
    def simulated_steps(self) -> int:
        """Physics steps simulated so far, over all models."""
        return sum(e.simulated_steps for e in self.evaluators)

    def motion(self, z: np.ndarray):
        """The motion simulated for z (n,) (the same on every model)."""
        return self.evaluators[0].motion(z)

    def __call__(
        self, zs: np.ndarray, base: Point | None = None, probes: bool = False
    ) -> list[Point]:
        """Evaluate zs (B, n) on every model; see engine.enhance.evaluator.Evaluator."""
        ctx: RobustContext | None = None
        if probes and base is not None:
            ctx = base.context if isinstance(base.context, RobustContext) else None
            if ctx is None:  # e.g. a resumed iterate: score it once (its states are kept too)
                again = self(np.atleast_2d(base.z))[0].context
                ctx = again if isinstance(again, RobustContext) else None  # None: it fell
        per_model = []
        for i, ev in enumerate(self.evaluators):
            inner_base = ctx.inner[i] if ctx is not None else base
            per_model.append(ev(zs, inner_base, probes))
        return [self._combine(zs[b], [pts[b] for pts in per_model], ctx) for b in range(len(zs))]

    def _combine(self, z: np.ndarray, pts: list[Point], base: RobustContext | None) -> Point:
        """One robust point from the models' points of z (a fall in any model is a fall)."""
        fell = any(p.fell for p in pts)
        chi = np.array([p.chi for p in pts])
        if fell:
            return Point(np.array(z, dtype=float), math.inf, True, None, None)
        f, scales = objective(chi, self.lam)
        use = base.scales if base is not None else scales
        residuals = None
        rs = [p.residuals for p in pts if p.residuals is not None]
        if len(rs) == len(pts):
            parts = [r if s == 1.0 else s * r for r, s in zip(rs, use, strict=True)]
            residuals = parts[0] if len(parts) == 1 else np.concatenate(parts)
        inner = tuple(Point(p.z, p.chi, p.fell, None, p.context) for p in pts)
        ctx = RobustContext(chi, scales, inner)
        return Point(np.array(z, dtype=float), f, False, residuals, ctx)


def robust_evaluator(
    robot: Robot,
    nominal: SimulationEvaluator,
    settings: EnhanceSettings,
) -> RobustEvaluator:
    """The robust evaluator of ``settings.robust`` models drawn with ``settings.robust_seed``.

    Every model's evaluator is ``nominal``'s (same space, backend, reference, weights, grid and
    export transform) on a perturbed robot; the ranges are ``settings.robust_ranges`` when given,
    else the defaults with a calibration overlay's fitted uncertainty (``ranges_for``).
    """
    try:
        given = settings.robust_ranges
        ranges = RobustRanges.from_dict(given) if given is not None else ranges_for(robot)
    except RobustError as e:
        raise EnhanceError(str(e)) from e
    models = [
        perturbed_robot(robot, p)
        for p in draw(robot, settings.robust, settings.robust_seed, ranges)
    ]
    evaluators = [
        SimulationEvaluator(
            m,
            nominal.space,
            nominal.backend,
            nominal.reference,
            nominal.weights,
            nominal.sim,
            nominal.prefix_reuse,
            nominal.transform,
        )  # fmt: skip
        for m in models
    ]
    log.info("robust enhancement: %d models (seed %d), ranges %s", len(models),
             settings.robust_seed, ranges.to_dict())  # fmt: skip
    return RobustEvaluator(evaluators, settings.robust_lambda)
