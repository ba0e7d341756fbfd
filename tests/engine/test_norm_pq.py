"""The norm on positions and quaternions equals the matrix form, including near π and zero."""

from __future__ import annotations

import numpy as np
import pytest

from engine.kinematics.rotations import exp_so3, quaternion_wxyz
from engine.norm import residuals
from engine.norm.pq import PQReference, chi_of_residuals, residuals_pq


class _Ref:
    def __init__(self, times, Ts):
        self.times, self.Ts_world_segment = times, Ts


def _poses(rotvecs: np.ndarray, positions: np.ndarray) -> np.ndarray:
    T = np.zeros(rotvecs.shape[:-1] + (4, 4))
    T[..., :3, :3] = exp_so3(rotvecs.reshape(-1, 3)).reshape(rotvecs.shape + (3,))
    T[..., :3, 3] = positions
    T[..., 3, 3] = 1.0
    return T


def test_residuals_match_the_matrix_form_for_any_rotation():
    rng = np.random.default_rng(3)
    N, S = 7, 5
    times = np.linspace(0.0, 0.12, N)
    T_ref = _poses(rng.normal(size=(N, S, 3)), rng.normal(size=(N, S, 3)))
    err = rng.normal(size=(2, N, S, 3))
    err[0, 0] = 0.0  # no rotation error at all
    axis = err[1, 1] / np.linalg.norm(err[1, 1], axis=-1, keepdims=True)
    err[1, 1] = axis * (np.pi - 1e-7)  # nearly half a turn
    err[1, 2] *= 1e-9  # tiny errors
    T_dyn = np.matmul(T_ref, _poses(err, rng.normal(size=(2, N, S, 3)) * 0.01))
    ref = _Ref(times, T_ref)
    w = np.abs(rng.normal(size=(S, 6)))
    expected = residuals(T_ref, T_dyn, times, w)
    q_dyn = quaternion_wxyz(T_dyn[..., :3, :3])
    q_dyn[1, 3] *= -1.0  # q and −q are the same rotation
    got = residuals_pq(PQReference.of(ref, w), T_dyn[..., :3, 3], q_dyn).reshape(2, -1)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(chi_of_residuals(got), np.sqrt(np.sum(expected**2, axis=1)))
    part = residuals_pq(PQReference.of(ref, w), T_dyn[:, 2:5, :, :3, 3], q_dyn[:, 2:5], slice(2, 5))
    np.testing.assert_array_equal(part, got.reshape(2, N, S, 6)[:, 2:5])


def test_a_mismatched_reference_is_refused():
    T = np.tile(np.eye(4), (3, 2, 1, 1))
    with pytest.raises(ValueError, match="do not match its 4 times"):
        PQReference.of(_Ref(np.arange(4) * 0.1, T))
