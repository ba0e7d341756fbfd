"""The norm's residuals on positions and quaternions, the simulator's own output (method.md §4).

The same ΔΓ as ``engine.norm.chi.pose_error`` — position error in the world frame [m] and the
rotation vector of R_refᵀ R_dyn [rad] — computed without building rotation matrices:
q_err = q̄_ref ⊗ q_dyn, log(q_err) = 2·atan2(‖v‖, w)·v/‖v‖ (sign chosen so w ≥ 0, the angle in
[0, π]). It agrees with the matrix form to rounding (~1e-15) and costs a fraction of it, so the
dynamic model can score samples block by block while MuJoCo simulates the next block.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.kinematics.reference import Reference
from engine.kinematics.rotations import quaternion_wxyz
from engine.norm.chi import trapezoid_weights, weight_matrix
from engine.norm.weights import Weights


@dataclass(frozen=True, eq=False)
class PQReference:
    """Γ_Kin as positions and conjugate quaternions with the residual scale of every sample.

    Attributes:
        times: the grid (N,) [s].
        positions: reference segment origins (N, J+1, 3) [m].
        conj_quaternions: conjugates of the reference orientations (N, J+1, 4), w x y z.
        scale: √c_i · w_{j,c} (N, J+1, 6) [√s·weights] (c: trapezoid weights, w: W).
    """

    times: np.ndarray
    positions: np.ndarray
    conj_quaternions: np.ndarray
    scale: np.ndarray

    @classmethod
    def of(cls, reference: Reference, weights: Weights | np.ndarray | None = None) -> PQReference:
        """From a reference with ``times`` (N,) [s] and ``Ts_world_segment`` (N, J+1, 4, 4)."""
        Ts = np.asarray(reference.Ts_world_segment, dtype=float)
        times = np.asarray(reference.times, dtype=float)
        c = trapezoid_weights(times)
        if Ts.ndim != 4 or Ts.shape[-2:] != (4, 4) or Ts.shape[0] != c.shape[0]:
            raise ValueError(f"reference poses {Ts.shape} do not match its {c.shape[0]} times")
        w = weight_matrix(weights, Ts.shape[1])
        q = quaternion_wxyz(Ts[..., :3, :3])
        q[..., 1:] *= -1.0
        scale = np.sqrt(c)[:, None, None] * w
        return cls(times, Ts[..., :3, 3].copy(), q, scale)

    @property
    def n_residuals(self) -> int:
        """Length of one simulation's residual vector, N·(J+1)·6."""
        return int(self.scale.size)


def residuals_pq(
    ref: PQReference,
    positions: np.ndarray,
    quaternions: np.ndarray,
    samples: slice | np.ndarray = slice(None),
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Residuals (..., n, J+1, 6) of poses (..., n, J+1, 3) [m] and (..., n, J+1, 4) (w x y z).

    ``samples`` selects the n reference samples the poses belong to (a slice or index array);
    ``out``: an array (or view) of the result's shape to write into. Σ r² over a whole grid is
    χ²; the orientation part is the rotation vector of R_refᵀ R_dyn.
    """
    if out is None:
        out = np.empty(np.shape(positions)[:-1] + (6,))
    np.subtract(positions, ref.positions[samples], out=out[..., :3])
    a = ref.conj_quaternions[samples]
    b = np.asarray(quaternions, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    w = aw * bw - ax * bx - ay * by - az * bz
    v = out[..., 3:]
    v[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    v[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    v[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    sign = np.where(w < 0.0, -1.0, 1.0)
    w = np.abs(w)
    s = np.sqrt(np.sum(v * v, axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(s > 0.0, 2.0 * np.arctan2(s, w) / s, 2.0 / np.maximum(w, 1e-300))
    v *= (sign * factor)[..., None]
    out *= ref.scale[samples]
    return out


def chi_of_residuals(flat: np.ndarray, rows: int = 16) -> np.ndarray:
    """χ (B,) = √Σ r² of residual vectors (B, R), a few rows at a time (small temporaries).

    Each row's sum is NumPy's pairwise sum of that row alone, so a simulation's χ does not
    depend on the batch it was simulated in (einsum's does).
    """
    out = np.empty(flat.shape[0])
    for lo in range(0, flat.shape[0], rows):
        part = flat[lo : lo + rows]
        out[lo : lo + rows] = np.sqrt(np.sum(part * part, axis=1))
    return out
