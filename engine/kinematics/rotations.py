"""Rotation and rigid-transform helpers, vectorised over any leading batch shape.

The rotation-vector logarithm is the one the norm χ uses for orientation errors:

.. math::
    \\log(R) = \\theta\\, a, \\qquad R = \\exp([\\theta a]_\\times),\\ \\theta \\in [0, \\pi]

computed from the skew part where that is well conditioned and from the symmetric part near
θ = π, so it is accurate over the whole range.
"""

from __future__ import annotations

import math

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


def angle_between(dR: np.ndarray) -> float:
    """The angle [rad] between two rotations R_a, R_b (3, 3) from dR = R_a − R_b, via
    ‖dR‖_F = 2√2 sin(θ/2): to 1e-9 relative up to 3 rad, ~1e-8 rad at π."""
    return 2.0 * math.asin(min(math.sqrt(float(np.sum(dR**2))) / (2.0 * math.sqrt(2.0)), 1.0))


def pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(distance [m], angle [rad]) between two poses (4, 4) (or their top (3, 4) rows); the angle
    as ``angle_between``. Scalar arithmetic: for one pair, ~5× faster than the numpy calls."""
    d = (np.asarray(T_a, dtype=float)[:3] - np.asarray(T_b, dtype=float)[:3]).tolist()
    dp = math.sqrt(d[0][3] ** 2 + d[1][3] ** 2 + d[2][3] ** 2)
    frob2 = sum(v * v for row in d for v in row[:3])
    return dp, 2.0 * math.asin(min(math.sqrt(frob2) / (2.0 * math.sqrt(2.0)), 1.0))


def is_rotation(R: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether R (3, 3) is a rotation: orthonormal to ``tol`` (each entry of RᵀR − I) and
    det R > 0. Scalar arithmetic, for one matrix on a hot path."""
    a, b, c = np.asarray(R, dtype=float)[:3, :3].tolist()
    dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2]  # noqa: E731
    defect = (dot(a, a) - 1.0, dot(b, b) - 1.0, dot(c, c) - 1.0, dot(a, b), dot(a, c), dot(b, c))
    det = dot(a, (b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]))
    return max(map(abs, defect)) <= tol and det > 0.0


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
    out = np.empty(R.shape[:-2] + (3,))
    np.subtract(R[..., 2, 1], R[..., 1, 2], out=out[..., 0])  # 2 sin θ · a
    np.subtract(R[..., 0, 2], R[..., 2, 0], out=out[..., 1])
    np.subtract(R[..., 1, 0], R[..., 0, 1], out=out[..., 2])
    cos2 = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0  # 2 cos θ
    sin2 = np.sqrt(np.einsum("...i,...i->...", out, out))  # 2 sin θ
    theta = np.arctan2(sin2, cos2)
    small = sin2 < 1e-12
    factor = np.divide(theta, sin2, out=np.full_like(theta, 0.5), where=~small)
    out *= factor[..., None]
    near_pi = cos2 < 2.0 * _NEAR_PI_COS
    if np.any(near_pi):
        vee = (
            0.5
            * np.stack(
                [
                    R[..., 2, 1] - R[..., 1, 2],
                    R[..., 0, 2] - R[..., 2, 0],
                    R[..., 1, 0] - R[..., 0, 1],
                ],
                axis=-1,
            )[near_pi]
        )
        cos = np.clip(0.5 * cos2[near_pi], -1.0, 1.0)
        out[near_pi] = _log_near_pi(R[near_pi], vee, cos, theta[near_pi])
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


def quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) [w x y z], w ≥ 0, of rotation matrices (..., 3, 3) (Shepperd)."""
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    cand = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    best = np.argmax(cand, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    # Each case divides by its own largest component, 4|q_i| ≥ 1, so none is ill-conditioned.
    w = best == 0
    q[w] = _quat_case(R[w], 0)
    for i in (1, 2, 3):
        m = best == i
        q[m] = _quat_case(R[m], i)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def _quat_case(R: np.ndarray, i: int) -> np.ndarray:
    """Quaternions (M, 4) from rotations (M, 3, 3) whose component i (0 = w) is the largest."""
    r = lambda a, b: R[:, a, b]  # noqa: E731
    if i == 0:
        s = 2.0 * np.sqrt(np.maximum(1.0 + r(0, 0) + r(1, 1) + r(2, 2), 1e-300))
        return np.stack(
            [s / 4, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s], -1
        )
    a, b, c = (i - 1, i % 3, (i + 1) % 3)
    s = 2.0 * np.sqrt(np.maximum(1.0 + r(a, a) - r(b, b) - r(c, c), 1e-300))
    out = np.empty((R.shape[0], 4))
    out[:, 0] = (r(c, b) - r(b, c)) / s
    out[:, 1 + a] = s / 4
    out[:, 1 + b] = (r(a, b) + r(b, a)) / s
    out[:, 1 + c] = (r(a, c) + r(c, a)) / s
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a ⊗ b (..., 4) of quaternions (..., 4) [w x y z]."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)  # fmt: skip


def quat_exp(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) [w x y z] of rotation vectors (..., 3) [rad]."""
    v = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(angle > 1e-12, np.sin(half) / angle, 0.5 - angle * angle / 48.0)
    return np.concatenate([np.cos(half), k * v], axis=-1)
