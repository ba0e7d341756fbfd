"""χ of simulated motions against a kinematic reference, reduced chunk by chunk (method.md §4).

χ and the residuals are ``engine.norm.chi``'s own (``residuals``, then √Σr² per simulation),
applied a few simulations at a time: bit-identical to scoring each rollout with engine.norm,
without the large temporaries of a whole batch. A gradient is ~200 simulations; their poses
are reduced one chunk at a time, so memory stays at one chunk's poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from engine.dynamics.model import DynamicModel
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout, poses_from_pq
from engine.dynamics.simulate import Evaluation, _as_list, _chunks, _fall_fields
from engine.motion import Motion
from engine.norm.chi import residuals as norm_residuals

_SUB = 4  # simulations scored at a time (cache-sized temporaries)


def score(
    times: np.ndarray,
    Ts_ref: np.ndarray,
    positions: np.ndarray,
    quaternions: np.ndarray,
    weights=None,
    residuals_out: np.ndarray | None = None,
) -> np.ndarray:
    """χ (B,) of poses (B, N, J+1, 3) [m] / (B, N, J+1, 4) against Ts_ref (N, J+1, 4, 4).

    Writes the residual vectors (B, N·(J+1)·6) into ``residuals_out`` if given.
    """
    B = positions.shape[0]
    chi = np.empty(B)
    for lo in range(0, B, _SUB):
        s = slice(lo, min(lo + _SUB, B))
        Ts = poses_from_pq(positions[s], quaternions[s])
        r = norm_residuals(Ts_ref, Ts, times, weights)  # (b, R)
        chi[s] = np.sqrt(np.sum(r * r, axis=1))
        if residuals_out is not None:
            residuals_out[s] = r
    return chi


def evaluate_rollout(rollout: Rollout, reference, weights=None, with_residuals: bool = False):
    """χ (B,) and, if asked, residuals (B, N·(J+1)·6) of a rollout against ``reference``."""
    Ts_ref = np.asarray(reference.Ts_world_segment, dtype=float)
    times = np.asarray(reference.times, dtype=float)
    B = rollout.n_sims
    res = np.empty((B, Ts_ref[..., 0, 0].size * 6)) if with_residuals else None
    return score(times, Ts_ref, rollout.positions, rollout.quaternions, weights, res), res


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
    res_all = np.empty((B, Ts_ref[..., 0, 0].size * 6)) if with_residuals else None
    for lo, res in _chunks(model, ms, times, prefix):
        hi = lo + res.positions.shape[0]
        out = None if res_all is None else res_all[lo:hi]
        chi[lo:hi] = score(times, Ts_ref, res.positions, res.quaternions, weights, out)
        final[lo:hi] = poses_from_pq(res.positions[:, -1], res.quaternions[:, -1])
        f, ft, why = _fall_fields(model, times, res)
        fell[lo:hi], fall_time[lo:hi], steps[lo:hi] = f, ft, res.steps
        reasons[lo:hi] = why
    return Evaluation(chi, fell, fall_time, tuple(reasons), res_all, final, steps)
