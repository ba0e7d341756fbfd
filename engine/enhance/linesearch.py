"""A batched, fall-aware line search: α_n = argmin χ(P(z + α Λ)) inside D (fall = +∞)."""

from __future__ import annotations

import numpy as np

from engine.enhance.evaluator import Budget, Evaluator, Point, run_batch
from engine.enhance.space import DecisionSpace

ROUNDS = 4


def line_search(
    evaluate: Evaluator,
    space: DecisionSpace,
    point: Point,
    direction: np.ndarray,
    alpha0: float,
    budget: Budget,
    n_points: int = 4,
) -> tuple[Point, float] | None:
    """The lowest-χ point found along the projected ray, and its α; None if none beats point.

    Each round evaluates ``n_points`` step lengths as one batch (geometric, factor 2): it grows
    while the longest step is best, shrinks while nothing is lower, then one parabolic
    refinement around the best of the bracket.
    """
    tried: dict[float, Point] = {}

    def batch(alphas: list[float]) -> None:
        zs = [space.project(point.z + a * direction) for a in alphas]
        for a, p in zip(alphas, run_batch(evaluate, budget, np.array(zs), point), strict=True):
            tried[a] = p

    ladder = alpha0 * 2.0 ** (np.arange(n_points) - (n_points - 1) // 2)
    batch(list(ladder))
    for _ in range(ROUNDS):
        best = _best(tried, point.chi)
        if best is None:  # nothing lower: shrink below the smallest tried
            lo = min(tried)
            batch(list(lo * 2.0 ** -(np.arange(n_points) + 1)))
        elif best == max(tried) and not tried[best].fell:
            batch(list(best * 2.0 ** (np.arange(n_points) + 1)))
        else:
            break
    best = _best(tried, point.chi)
    if best is None:
        return None
    a_ref = _parabola(tried, best, point)
    if a_ref is not None and a_ref not in tried:
        batch([a_ref])
    best = _best(tried, point.chi)  # the parabola's point can only lower the best
    return None if best is None else (tried[best], best)


def _best(tried: dict[float, Point], below: float) -> float | None:
    """The α of the lowest χ below ``below`` among the tried points (None if none)."""
    ok = [(p.chi, a) for a, p in tried.items() if not p.fell and p.chi < below]
    return min(ok)[1] if ok else None


def _parabola(tried: dict[float, Point], best: float, point: Point) -> float | None:
    """Vertex of the parabola through the best α and its neighbours (α = 0 is the point)."""
    alphas = sorted([0.0, *tried])
    chis = {0.0: point.chi, **{a: p.chi for a, p in tried.items()}}
    i = alphas.index(best)
    if i == 0 or i == len(alphas) - 1:
        return None
    a, b, c = alphas[i - 1], alphas[i], alphas[i + 1]
    fa, fb, fc = chis[a], chis[b], chis[c]
    if not np.isfinite(fc) or not np.isfinite(fa):
        return None
    den = (b - a) * (fb - fc) - (b - c) * (fb - fa)
    if den == 0:
        return None
    v = b - 0.5 * ((b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)) / den
    return float(v) if a < v < c else None
