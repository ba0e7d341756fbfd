"""χ of simulated motions against a kinematic reference, reduced chunk by chunk (method.md §4).

A gradient is ~200 simulations; their poses are converted to χ (and, if asked, the residual
vectors) one chunk at a time, so memory stays at one chunk's poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from engine.dynamics.model import DynamicModel
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import poses_from_pq
from engine.dynamics.simulate import Evaluation, _as_list, _chunks, _fall_fields
from engine.motion import Motion
from engine.norm.chi import residuals as norm_residuals


def simulate_norm(
    model: DynamicModel,
    motions: Motion | Sequence[Motion],
    reference,
    weights=None,
    with_residuals: bool = False,
    prefix: Nominal | None = None,
) -> Evaluation:
    """Simulate B motions on ``reference.times`` and score each against it.

    Args:
        model: the dynamic model.
        motions: one motion or B variants.
        reference: Γ_Kin with ``times`` (N,) [s] (on the step grid) and ``Ts_world_segment``
            (N, J+1, 4, 4) [m], e.g. ``engine.kinematics.reference.kinematic_reference``.
        weights: ``engine.norm.weights.Weights`` or a (J+1, 6) array; None = default W.
        with_residuals: also return the residual vectors (B, N·(J+1)·6).
        prefix: a nominal on the same grid to start variants from (exact, see prefix.py).
    """
    ms = _as_list(motions)
    times = np.asarray(reference.times, dtype=float)
    Ts_ref = np.asarray(reference.Ts_world_segment, dtype=float)
    B = len(ms)
    chi = np.empty(B)
    final = np.empty((B, Ts_ref.shape[1], 4, 4))
    fell, fall_time, steps = np.zeros(B, bool), np.full(B, np.nan), np.zeros(B, np.int64)
    reasons: list[str] = [""] * B
    res_all = None
    for lo, res in _chunks(model, ms, times, prefix):
        hi = lo + res.positions.shape[0]
        Ts = poses_from_pq(res.positions, res.quaternions)
        r = norm_residuals(Ts_ref, Ts, times, weights)  # (b, R)
        chi[lo:hi] = np.sqrt(np.sum(r * r, axis=1))
        if with_residuals:
            if res_all is None:
                res_all = np.empty((B, r.shape[1]))
            res_all[lo:hi] = r
        final[lo:hi] = Ts[:, -1]
        f, ft, why = _fall_fields(model, times, res)
        fell[lo:hi], fall_time[lo:hi], steps[lo:hi] = f, ft, res.steps
        reasons[lo:hi] = why
    return Evaluation(chi, fell, fall_time, tuple(reasons), res_all, final, steps)
