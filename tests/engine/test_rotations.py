"""Rotation helpers: log/exp of SO(3) over the whole range, rigid inverses."""

from __future__ import annotations

import mujoco
import numpy as np

from engine.kinematics.rotations import (
    angle_between,
    exp_so3,
    invert_transforms,
    log_so3,
    quaternion_wxyz,
    rotation_z,
    yaw_of,
)


def random_axes(n: int, seed: int = 0) -> np.ndarray:
    a = np.random.default_rng(seed).normal(size=(n, 3))
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def test_log_inverts_exp_from_zero_to_just_below_pi():
    axes = random_axes(400)
    angles = np.concatenate(
        [[0.0, 1e-14, 1e-9, 1e-6, 0.1, 1.0, 2.0, 2.7, 3.0, 3.1], np.pi - np.logspace(-12, -2, 10)]
    )
    v = (angles[:, None, None] * axes[None]).reshape(-1, 3)
    np.testing.assert_allclose(log_so3(exp_so3(v)), v, atol=1e-9)


def test_log_at_exactly_pi_gives_the_axis_up_to_sign():
    axes = random_axes(50, seed=1)
    w = log_so3(exp_so3(np.pi * axes))
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), np.pi, atol=1e-9)
    np.testing.assert_allclose(np.abs(np.sum(w * axes, axis=-1)), np.pi, atol=1e-9)
    np.testing.assert_allclose(exp_so3(w), exp_so3(np.pi * axes), atol=1e-9)


def test_log_keeps_any_batch_shape():
    v = 0.5 * random_axes(24).reshape(2, 3, 4, 3)
    out = log_so3(exp_so3(v))
    assert out.shape == (2, 3, 4, 3)
    np.testing.assert_allclose(out, v, atol=1e-12)


def test_exp_gives_rotations_and_matches_rotation_z():
    R = exp_so3(np.array([[0.0, 0.0, 0.4], [1.0, 2.0, -0.5]]))
    np.testing.assert_allclose(
        R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-14
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(R[0], rotation_z(0.4), atol=1e-15)
    assert abs(yaw_of(R[0]) - 0.4) < 1e-15


def test_invert_transforms_gives_the_identity_when_composed():
    T = np.tile(np.eye(4), (5, 1, 1))
    T[:, :3, :3] = exp_so3(random_axes(5) * 1.3)
    T[:, :3, 3] = np.arange(15).reshape(5, 3)
    np.testing.assert_allclose(
        invert_transforms(T) @ T, np.broadcast_to(np.eye(4), T.shape), atol=1e-13
    )


def test_quaternions_rebuild_the_rotation_in_mujoco():
    angles = np.concatenate([[0.0, 1e-9, np.pi - 1e-9, np.pi], np.linspace(0.1, 3.1, 40)])
    v = (angles[:, None, None] * random_axes(6, seed=2)[None]).reshape(-1, 3)
    R = exp_so3(v)
    q = quaternion_wxyz(R)
    assert np.all(q[:, 0] >= 0)
    for qi, Ri in zip(q, R, strict=True):
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, qi)
        np.testing.assert_allclose(m.reshape(3, 3), Ri, atol=1e-12)


def test_angle_between_two_rotations_from_zero_to_pi():
    for angle in (0.0, 1e-9, 1e-4, 0.3, 2.0, np.pi - 1e-6, np.pi):
        R_a, R_b = rotation_z(0.7), rotation_z(0.7 + angle)
        tol = 1e-9 * angle + 1e-15 if angle < 3.0 else 1e-7  # asin is flat near π
        assert abs(angle_between(R_a - R_b) - angle) <= tol
