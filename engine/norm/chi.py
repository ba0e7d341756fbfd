"""The pose error ΔΓ, the norm χ, its breakdown and its residual vector (method.md §4).

.. math::
    \\Delta\\Gamma_j(t) = \\begin{pmatrix} p_j^{Dyn}(t) - p_j^{Kin}(t) \\\\
        \\log\\big(R_j^{Kin}(t)^\\top R_j^{Dyn}(t)\\big) \\end{pmatrix} \\in \\mathbb{R}^6,
    \\qquad
    E(t)^2 = \\sum_{j=0}^{J} \\lVert w_j \\odot \\Delta\\Gamma_j(t) \\rVert^2,

    \\chi = \\Big( \\int_0^T E(t)^2\\, dt \\Big)^{1/2}
          \\approx \\Big( \\sum_{i=0}^{N-1} c_i\\, E(t_i)^2 \\Big)^{1/2},

with the trapezoid weights c_0 = (t_1 − t_0)/2, c_i = (t_{i+1} − t_{i−1})/2, c_{N−1} =
(t_{N−1} − t_{N−2})/2 on the given (possibly non-uniform) grid. The residuals
r_{i,j,c} = √c_i · w_{j,c} · ΔΓ_{j,c}(t_i) satisfy Σ r² = χ². Position errors are in the world
frame [m], orientation errors are rotation vectors [rad] in the reference segment's frame.
Arrays on the dynamic side carry any leading batch shape (...) so one call scores many
simulations against one reference.
"""

from __future__ import annotations

import functools
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from engine.kinematics.rotations import log_so3
from engine.norm.weights import Weights


def pose_error(Ts_ref: np.ndarray, Ts_dyn: np.ndarray) -> np.ndarray:
    """ΔΓ (..., N, J+1, 6): [p_dyn − p_ref [m], log(R_refᵀ R_dyn) [rad]] per sample and segment.

    Args:
        Ts_ref: reference poses Ts_world_segment (N, J+1, 4, 4) (any shape broadcasting to Ts_dyn).
        Ts_dyn: simulated poses (..., N, J+1, 4, 4).
    """
    Ts_ref = np.asarray(Ts_ref, dtype=float)
    Ts_dyn = np.asarray(Ts_dyn, dtype=float)
    if Ts_ref.shape[-2:] != (4, 4) or Ts_dyn.shape[-2:] != (4, 4):
        raise ValueError(f"poses must be (..., 4, 4), got {Ts_ref.shape} and {Ts_dyn.shape}")
    if Ts_dyn.shape[-4:] != Ts_ref.shape[-4:]:
        raise ValueError(
            f"Ts_dyn {Ts_dyn.shape} must end in the reference's (N, J+1, 4, 4) = {Ts_ref.shape}"
        )
    out = np.empty(np.broadcast_shapes(Ts_ref.shape, Ts_dyn.shape)[:-2] + (6,))
    out[..., :3] = Ts_dyn[..., :3, 3] - Ts_ref[..., :3, 3]
    out[..., 3:] = log_so3(np.matmul(np.swapaxes(Ts_ref[..., :3, :3], -1, -2), Ts_dyn[..., :3, :3]))
    return out


def trapezoid_weights(times: np.ndarray) -> np.ndarray:
    """Trapezoid quadrature weights c (N,) [s] on a non-decreasing grid ``times`` (N,) [s]."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"times must be a finite (N,) array [s] with N >= 1, got {t.shape}")
    dt = np.diff(t)
    if np.any(dt < 0):
        i = int(np.argmax(dt < 0))
        raise ValueError(f"times must be non-decreasing; t[{i}]={t[i]} > t[{i + 1}]={t[i + 1]}")
    c = np.zeros_like(t)
    c[:-1] += 0.5 * dt
    c[1:] += 0.5 * dt
    return c


def weight_matrix(weights: Weights | np.ndarray | None, n_segments: int) -> np.ndarray:
    """W as an array (J+1, 6); None gives the default (1 position, 0.1 orientation)."""
    if weights is None:
        weights = Weights.uniform([f"segment{j}" for j in range(n_segments)])
    w = weights.w if isinstance(weights, Weights) else np.asarray(weights, dtype=float)
    if w.shape != (n_segments, 6):
        raise ValueError(
            f"weights must be ({n_segments}, 6) for {n_segments} segments, got {w.shape}"
        )
    return w


def residuals(
    Ts_ref: np.ndarray,
    Ts_dyn: np.ndarray,
    times: np.ndarray,
    weights: Weights | np.ndarray | None = None,
) -> np.ndarray:
    """Residuals r (..., N·(J+1)·6) [√s·weighted units] with Σ r² = χ² (sample-major order)."""
    c, w = _grid_and_weights(Ts_ref, Ts_dyn, times, weights)
    scale = np.sqrt(c)[:, None, None] * w  # (N, J+1, 6)

    def one(dyn: np.ndarray) -> tuple[np.ndarray]:
        r = scale * pose_error(Ts_ref, dyn)
        return (r.reshape(r.shape[:-3] + (-1,)),)

    return _over_batch(one, Ts_dyn)[0]


def chi(
    Ts_ref: np.ndarray,
    Ts_dyn: np.ndarray,
    times: np.ndarray,
    weights: Weights | np.ndarray | None = None,
) -> np.ndarray:
    """χ (...) [√s·weighted units]: the weighted L2 pose error over the grid ``times`` (N,) [s]."""
    c, w = _grid_and_weights(Ts_ref, Ts_dyn, times, weights)
    scale2 = c[:, None, None] * w**2  # (N, J+1, 6)

    def one(dyn: np.ndarray) -> tuple[np.ndarray]:
        d = pose_error(Ts_ref, dyn)
        return (np.sqrt(np.tensordot(d * d, scale2, axes=3)),)

    return _over_batch(one, Ts_dyn)[0]


@dataclass(frozen=True)
class NormReport:
    """χ and its breakdown: Σ_j (position2 + orientation2) = Σ_i c_i e2_i = χ².

    Attributes:
        times: the grid (N,) [s].
        chi: χ (...).
        position2: per-segment ∫ ‖w_p ⊙ Δp_j‖² dt (..., J+1) [weighted m² s].
        orientation2: per-segment ∫ ‖w_o ⊙ Δφ_j‖² dt (..., J+1) [weighted rad² s].
        e2: E(t_i)² per sample (..., N) [weighted units², not yet times dt].
        segments: segment names (J+1,) when the weights carried them, else ().
    """

    times: np.ndarray
    chi: np.ndarray
    position2: np.ndarray
    orientation2: np.ndarray
    e2: np.ndarray
    segments: tuple[str, ...] = ()

    @property
    def segment_chi(self) -> np.ndarray:
        """Each segment's own χ_j (..., J+1): Σ_j χ_j² = χ²."""
        return np.sqrt(self.position2 + self.orientation2)

    @property
    def error(self) -> np.ndarray:
        """E(t_i) (..., N): the weighted pose error per sample."""
        return np.sqrt(self.e2)


def norm_report(
    Ts_ref: np.ndarray,
    Ts_dyn: np.ndarray,
    times: np.ndarray,
    weights: Weights | np.ndarray | None = None,
) -> NormReport:
    """χ with its per-segment (position, orientation) and per-time breakdown."""
    c, w = _grid_and_weights(Ts_ref, Ts_dyn, times, weights)
    w2 = w**2

    def one(dyn: np.ndarray) -> tuple[np.ndarray, ...]:
        d = pose_error(Ts_ref, dyn)
        sq = d * d * w2  # (..., N, J+1, 6)
        e2 = np.sum(sq, axis=(-2, -1))
        position2 = np.einsum("...ijc,i->...j", sq[..., :3], c)
        orientation2 = np.einsum("...ijc,i->...j", sq[..., 3:], c)
        return position2, orientation2, e2

    position2, orientation2, e2 = _over_batch(one, Ts_dyn)
    total = np.sqrt(np.sum(position2 + orientation2, axis=-1))
    segments = weights.segments if isinstance(weights, Weights) else ()
    return NormReport(np.array(times, dtype=float), total, position2, orientation2, e2, segments)


def _grid_and_weights(Ts_ref, Ts_dyn, times, weights) -> tuple[np.ndarray, np.ndarray]:
    """Trapezoid weights c (N,) [s] and W (J+1, 6), after checking poses, grid and weights."""
    Ts_ref, Ts_dyn = np.asarray(Ts_ref), np.asarray(Ts_dyn)
    if Ts_ref.ndim < 4 or Ts_ref.shape[-4:] != Ts_dyn.shape[-4:] or Ts_ref.shape[-2:] != (4, 4):
        raise ValueError(
            f"Ts_dyn {Ts_dyn.shape} must end in the reference's (N, J+1, 4, 4) = {Ts_ref.shape}"
        )
    n, n_segments = Ts_ref.shape[-4], Ts_ref.shape[-3]
    c = trapezoid_weights(times)
    if c.shape[0] != n:
        raise ValueError(f"times has {c.shape[0]} samples, the poses {n}")
    return c, weight_matrix(weights, n_segments)


_PARALLEL_MIN_POSES = 100_000  # below this many poses a thread pool costs more than it saves


@functools.cache
def _pool(workers: int) -> ThreadPoolExecutor:
    """The norm's shared thread pool (created on first use)."""
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="norm")


def _over_batch(fn, Ts_dyn: np.ndarray) -> tuple[np.ndarray, ...]:
    """fn over the leading batch of Ts_dyn (..., N, J+1, 4, 4), split across threads if large.

    NumPy releases the GIL inside its array loops, so chunks of the batch run in parallel.
    """
    Ts_dyn = np.asarray(Ts_dyn, dtype=float)
    lead = Ts_dyn.shape[:-4]
    workers = min(os.cpu_count() or 1, 32)
    n_batch = int(np.prod(lead)) if lead else 1
    if n_batch < 2 or workers < 2 or Ts_dyn.size // 16 < _PARALLEL_MIN_POSES:
        return fn(Ts_dyn)
    flat = Ts_dyn.reshape((n_batch,) + Ts_dyn.shape[-4:])
    parts = list(_pool(workers).map(fn, np.array_split(flat, min(workers, n_batch))))
    return tuple(
        np.concatenate([p[i] for p in parts]).reshape(lead + parts[0][i].shape[1:])
        for i in range(len(parts[0]))
    )
