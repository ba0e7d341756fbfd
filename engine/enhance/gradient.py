"""Finite-difference gradient and Jacobian with the paper's rule at the edge of D.

.. math::
    \\frac{\\partial\\chi}{\\partial z_i} \\approx \\frac{\\chi(z + h_i e_i) - \\chi(z)}{h_i}

If z + h_i e_i leaves D (the robot falls) or the bounds, −h_i is used instead; if that also
falls, the component is dropped for this iteration (its derivative is reported as 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.enhance.evaluator import Budget, Evaluator, Point, run_batch
from engine.enhance.space import DecisionSpace


@dataclass(frozen=True, eq=False)
class FDResult:
    """A finite-difference derivative at a point.

    Attributes:
        grad: dχ/dz (n,); 0 where dropped.
        jac: dr/dz (m, n) (a column-major view) or None; columns 0 where dropped.
        flipped: (n,) components whose forward step fell and used −h.
        dropped: (n,) components whose steps fell both ways.
        probes: every evaluated probe point.
    """

    grad: np.ndarray
    jac: np.ndarray | None
    flipped: np.ndarray
    dropped: np.ndarray
    probes: tuple[Point, ...]


def fd_gradient(
    evaluate: Evaluator,
    space: DecisionSpace,
    point: Point,
    budget: Budget,
    cols: np.ndarray | None = None,
) -> FDResult:
    """Forward differences of χ (and of the residuals, if any) at ``point``; only of the
    components ``cols`` (sorted indices) if given, the others then 0 and not dropped."""
    n = space.n
    idx = np.arange(n) if cols is None else np.asarray(cols, dtype=int)
    h = space.fd_step[idx]
    z = point.z
    sign = np.where(z[idx] + h <= space.upper[idx], 1.0, -1.0)
    steps = np.eye(n)[idx] * (sign * h)[:, None]  # one row per differenced component
    probes = run_batch(evaluate, budget, z + steps, point, probes=True) if idx.size else []
    used = list(probes)
    fell = np.array([p.fell for p in probes], dtype=bool)
    room = np.where(sign > 0, z[idx] - h >= space.lower[idx], z[idx] + h <= space.upper[idx])
    flip = np.flatnonzero(fell & room)
    flipped = np.zeros(n, dtype=bool)
    if flip.size:
        sign2 = -sign[flip]
        dz = np.eye(n)[idx[flip]] * (sign2 * h[flip])[:, None]
        again = run_batch(evaluate, budget, z + dz, point, probes=True)
        used += again
        for k, s2, p in zip(flip, sign2, again, strict=True):
            probes[k] = p
            sign[k] = s2
            flipped[idx[k]] = not p.fell
    dropped = np.zeros(n, dtype=bool)
    dropped[idx] = [p.fell for p in probes]
    step = sign * h
    chi = np.array([p.chi if not p.fell else point.chi for p in probes])
    grad = np.zeros(n)
    grad[idx] = np.where(dropped[idx], 0.0, (chi - point.chi) / step)
    jac = None
    if point.residuals is not None:
        r0 = point.residuals
        jac_t = np.zeros((n, r0.size))  # row i = column i of the Jacobian (contiguous writes)
        for i, p, s in zip(idx, probes, step, strict=True):
            if not p.fell:
                assert p.residuals is not None  # the evaluator returns residuals for all
                np.subtract(p.residuals, r0, out=jac_t[i])
                jac_t[i] /= s
        jac = jac_t.T
    return FDResult(grad, jac, flipped, dropped, tuple(used))


def central_gradient(
    evaluate: Evaluator, space: DecisionSpace, point: Point, budget: Budget, scale: float = 1.0
) -> np.ndarray:
    """Central differences of χ (n,) with steps ``scale``·h; NaN where a probe fell."""
    h = space.fd_step * scale
    eye = np.eye(space.n)
    zs = np.vstack([point.z + eye * h, point.z - eye * h])
    pts = run_batch(evaluate, budget, zs, point, probes=True)
    chi = np.array([np.nan if p.fell else p.chi for p in pts])
    return (chi[: space.n] - chi[space.n :]) / (2.0 * h)
