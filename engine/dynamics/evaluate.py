"""χ of simulated motions against a kinematic reference, reduced chunk by chunk (method.md §4).

The same χ as ``engine.norm.chi`` (its weights W and trapezoid weights c_i), with the pose error
computed from the recorded quaternions instead of rotation matrices, which is several times
cheaper for a batch:

.. math::
    \\Delta\\phi_j = \\log(R_{Kin,j}^\\top R_{Dyn,j})
        = 2\\,\\mathrm{atan2}(\\lVert v\\rVert, w)\\, \\frac{v}{\\lVert v\\rVert}, \\qquad
    (w, v) = \\pm\\, \\bar q_{Kin,j} \\otimes q_{Dyn,j},\\ w \\ge 0.

A gradient is ~200 simulations; their poses are reduced to χ (and, if asked, the residual
vectors) one chunk at a time, so memory stays at one chunk's poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from engine.dynamics.model import DynamicModel
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout, poses_from_pq
from engine.dynamics.simulate import Evaluation, _as_list, _chunks, _fall_fields
from engine.motion import Motion
from engine.norm.chi import trapezoid_weights, weight_matrix


def quaternions_of(Ts: np.ndarray) -> np.ndarray:
    """Unit quaternions w x y z (..., 4) of the rotations of poses (..., 4, 4)."""
    R = np.asarray(Ts, dtype=float)[..., :3, :3].reshape(-1, 9)
    q = np.empty((R.shape[0], 4))
    for i in range(R.shape[0]):
        mujoco.mju_mat2Quat(q[i], R[i])
    return q.reshape(np.shape(Ts)[:-2] + (4,))


def weighted_errors(
    times: np.ndarray,
    p_ref: np.ndarray,
    q_ref: np.ndarray,
    positions: np.ndarray,
    quaternions: np.ndarray,
    weights=None,
) -> np.ndarray:
    """√c_i · W ⊙ ΔΓ (B, N, J+1, 6): residuals with Σ r² = χ² per simulation.

    Args:
        times: the grid (N,) [s]; p_ref (N, J+1, 3) [m] and q_ref (N, J+1, 4): Γ_Kin.
        positions (B, N, J+1, 3) [m], quaternions (B, N, J+1, 4): Γ_Dyn.
        weights: ``engine.norm.weights.Weights``, a (J+1, 6) array or None (default W).
    """
    out = np.empty(positions.shape[:-1] + (6,))
    _score(times, p_ref, q_ref, positions, quaternions, weights, residuals_out=out)
    return out


def _score(times, p_ref, q_ref, positions, quaternions, weights, residuals_out=None) -> np.ndarray:
    """χ (B,), writing the residuals into ``residuals_out`` (B, N, J+1, 6) if given.

    Works a few simulations at a time in a small buffer (cache-sized, no large temporaries).
    """
    w = weight_matrix(weights, p_ref.shape[1])
    scale = w * np.sqrt(trapezoid_weights(times))[:, None, None]  # (N, J+1, 6)
    a = np.ascontiguousarray(np.moveaxis(q_ref, -1, 0))  # (4, N, J+1): contiguous components
    B = positions.shape[0]
    chi2 = np.empty(B)
    buf = np.empty((min(_SUB, B),) + positions.shape[1:-1] + (6,))
    for lo in range(0, B, _SUB):
        s = slice(lo, min(lo + _SUB, B))
        r = buf[: s.stop - lo]
        np.subtract(positions[s], p_ref, out=r[..., :3])
        r[..., 3:] = _rotation_errors(a, quaternions[s])
        r *= scale
        chi2[s] = np.einsum("bnjc,bnjc->b", r, r)
        if residuals_out is not None:
            residuals_out[s] = r
    return np.sqrt(chi2)


_SUB = 4


def _rotation_errors(a: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """log(R_refᵀ R_dyn) (b, N, J+1, 3) [rad]; a: q_ref as (4, N, J+1), q_dyn (b, N, J+1, 4)."""
    b0, b1, b2, b3 = np.ascontiguousarray(np.moveaxis(quaternions, -1, 0))
    a0, a1, a2, a3 = a  # conj(q_ref) ⊗ q_dyn = (e0, v)
    e0 = a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3
    v = np.empty((3,) + b0.shape)
    v[0] = a0 * b1 - a1 * b0 - a2 * b3 + a3 * b2
    v[1] = a0 * b2 + a1 * b3 - a2 * b0 - a3 * b1
    v[2] = a0 * b3 - a1 * b2 + a2 * b1 - a3 * b0
    n = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    small = n < 1e-12
    f = np.where(small, 2.0, 2.0 * np.arctan2(n, np.abs(e0)) / np.where(small, 1.0, n))
    f[e0 < 0] *= -1.0
    v *= f
    return np.moveaxis(v, 0, -1)


def evaluate_rollout(rollout: Rollout, reference, weights=None, with_residuals: bool = False):
    """χ (B,) and, if asked, residuals (B, N·(J+1)·6) of a rollout against ``reference``."""
    Ts_ref = np.asarray(reference.Ts_world_segment, dtype=float)
    res = np.empty(rollout.positions.shape[:-1] + (6,)) if with_residuals else None
    chi = _score(
        np.asarray(reference.times, dtype=float),
        Ts_ref[..., :3, 3],
        quaternions_of(Ts_ref),
        rollout.positions,
        rollout.quaternions,
        weights,
        res,
    )
    return chi, (res.reshape(res.shape[0], -1) if res is not None else None)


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
    p_ref, q_ref = Ts_ref[..., :3, 3], quaternions_of(Ts_ref)
    B = len(ms)
    chi = np.empty(B)
    final = np.empty((B, Ts_ref.shape[1], 4, 4))
    fell, fall_time, steps = np.zeros(B, bool), np.full(B, np.nan), np.zeros(B, np.int64)
    reasons: list[str] = [""] * B
    res_all = np.empty((B, Ts_ref[..., 0, 0].size * 6)) if with_residuals else None
    for lo, res in _chunks(model, ms, times, prefix):
        hi = lo + res.positions.shape[0]
        out = None if res_all is None else res_all[lo:hi].reshape(res.positions.shape[:-1] + (6,))
        chi[lo:hi] = _score(times, p_ref, q_ref, res.positions, res.quaternions, weights, out)
        final[lo:hi] = poses_from_last(res)
        f, ft, why = _fall_fields(model, times, res)
        fell[lo:hi], fall_time[lo:hi], steps[lo:hi] = f, ft, res.steps
        reasons[lo:hi] = why
    return Evaluation(chi, fell, fall_time, tuple(reasons), res_all, final, steps)


def poses_from_last(res) -> np.ndarray:
    """Segment poses at the last sample (b, J+1, 4, 4) [m] of a chunk result."""
    return poses_from_pq(res.positions[:, -1], res.quaternions[:, -1])
