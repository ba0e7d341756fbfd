"""Rotation and rigid-transform helpers, vectorised over any leading batch shape.

The rotation-vector logarithm is the one the norm χ uses for orientation errors:

.. math::
    \\log(R) = \\theta\\, a, \\qquad R = \\exp([\\theta a]_\\times),\\ \\theta \\in [0, \\pi]

computed from the skew part where that is well conditioned and from the symmetric part near
θ = π, so it is accurate over the whole range.
"""

from __future__ import annotations

import numpy as np

_NEAR_PI_COS = -0.9  # below this cos θ the axis is taken from the symmetric part


def invert_transforms(T_a_b: np.ndarray) -> np.ndarray:
    """Inverse rigid transforms T_b_a (..., 4, 4) of T_a_b (..., 4, 4) (rotation + translation)."""
    T_a_b = np.asarray(T_a_b, dtype=float)
    R_b_a = np.swapaxes(T_a_b[..., :3, :3], -1, -2)
    out = np.zeros_like(T_a_b)
    out[..., :3, :3] = R_b_a
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", R_b_a, T_a_b[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def rotation_z(yaw: np.ndarray | float) -> np.ndarray:
    """Rotations (..., 3, 3) about world z by ``yaw`` (...) [rad]."""
    yaw = np.asarray(yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.zeros(yaw.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = 1.0
    return out


def yaw_of(R_world_frame: np.ndarray) -> np.ndarray:
    """Heading (...) [rad] of a frame: the angle of its x axis projected on the world xy plane."""
    R = np.asarray(R_world_frame, dtype=float)
    return np.arctan2(R[..., 1, 0], R[..., 0, 0])


def exp_so3(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) [rad] (Rodrigues)."""
    w = np.asarray(rotvec, dtype=float)
    theta = np.linalg.norm(w, axis=-1)[..., None, None]
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * K + b * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad], norm in [0, π], of rotation matrices (..., 3, 3).

    Away from π the axis comes from the skew part (R − Rᵀ)/2 = sin θ [a]×; near π (cos θ < −0.9)
    from the largest column of (R + Rᵀ)/2 − cos θ·I = (1 − cos θ) a aᵀ, its sign from the skew part.
    """
    R = np.asarray(R, dtype=float)
    vee = 0.5 * np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
        axis=-1,
    )
    cos = np.clip(0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0), -1.0, 1.0)
    sin = np.linalg.norm(vee, axis=-1)
    theta = np.arctan2(sin, cos)
    safe_sin = np.where(sin > 1e-12, sin, 1.0)
    factor = np.where(sin > 1e-12, theta / safe_sin, 1.0 + theta**2 / 6.0)
    out = factor[..., None] * vee
    near_pi = cos < _NEAR_PI_COS
    if np.any(near_pi):
        out[near_pi] = _log_near_pi(R[near_pi], vee[near_pi], cos[near_pi], theta[near_pi])
    return out


def _log_near_pi(R: np.ndarray, vee: np.ndarray, cos: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rotation vectors (M, 3) for rotations (M, 3, 3) with cos θ < −0.9 (axis from a aᵀ)."""
    S = 0.5 * (R + np.swapaxes(R, -1, -2)) - cos[:, None, None] * np.eye(3)
    S = S / (1.0 - cos)[:, None, None]  # = a aᵀ
    col = np.argmax(np.diagonal(S, axis1=-2, axis2=-1), axis=-1)
    axis = S[np.arange(len(col)), :, col]
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    sign = np.where(np.einsum("...i,...i->...", axis, vee) < 0.0, -1.0, 1.0)
    return (sign * theta)[:, None] * axis
