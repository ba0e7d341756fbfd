"""The norm χ: pose error, trapezoid integral, breakdown, residuals and weights."""

from __future__ import annotations

import numpy as np
import pytest

from engine.kinematics import kinematic_reference, reference_grid
from engine.kinematics.rotations import exp_so3
from engine.motion import Motion
from engine.norm import (
    Weights,
    chi,
    norm_report,
    pose_error,
    residuals,
    segment_group,
    trapezoid_weights,
)
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def step_like(robot, bump_deg: float = 0.0) -> Motion:
    """A three-phase motion; ``bump_deg`` perturbs the middle keyframes (a 'dynamic' variant)."""
    names = robot.joints.names
    theta = np.tile(robot.joints.home, (4, 1))
    theta[1, names.index("left_hip_roll")] += np.radians(5.0)
    theta[2, names.index("left_knee")] += np.radians(20.0)
    theta[2, names.index("left_hip_pitch")] -= np.radians(15.0)
    theta[1:3] += np.radians(bump_deg) * np.sin(np.arange(len(names)))
    support = ("right_foot", "right_foot", "left_foot")
    return Motion(robot.name, names, theta, [0.3, 0.4, 0.5], support, order=3)


def poses(rotvecs: np.ndarray, positions: np.ndarray) -> np.ndarray:
    T = np.zeros(rotvecs.shape[:-1] + (4, 4))
    T[..., :3, :3] = exp_so3(rotvecs)
    T[..., :3, 3] = positions
    T[..., 3, 3] = 1.0
    return T


def test_chi_of_the_reference_against_itself_is_zero(robot):
    motion = step_like(robot)
    times = reference_grid(motion, 0.01)
    ref = kinematic_reference(robot, motion, times)
    assert chi(ref.Ts_world_segment, ref.Ts_world_segment, times) == 0.0
    report = norm_report(ref.Ts_world_segment, ref.Ts_world_segment, times, Weights.default(robot))
    assert report.chi == 0.0 and not np.any(report.segment_chi)


def test_hand_computed_chi_of_two_segments_on_a_non_uniform_grid():
    times = np.array([0.0, 0.5, 1.5])  # trapezoid weights c = [0.25, 0.75, 0.5] s
    R0 = np.array([0.3, -0.2, 0.5])  # the reference's segment-1 orientation
    rv_ref = np.zeros((3, 2, 3))
    rv_ref[:, 1] = R0
    p_ref = np.zeros((3, 2, 3))
    p_ref[:, 1] = [0.0, 0.1, 0.2]
    Ts_ref = poses(rv_ref, p_ref)
    Ts_dyn = Ts_ref.copy()
    Ts_dyn[:, 0, 0, 3] += 0.1  # segment 0 always 0.1 m ahead
    Ts_dyn[1, 1, :3, :3] = Ts_ref[1, 1, :3, :3] @ exp_so3(np.array([0.0, 0.0, 0.2]))  # 0.2 rad
    w = np.array([[1.0] * 3 + [0.1] * 3, [2.0] * 3 + [0.5] * 3])
    # E² = (1·0.1)² at every sample; plus (0.5·0.2)² at t = 0.5 s.
    expected2 = 0.01 * (0.25 + 0.75 + 0.5) + (0.5 * 0.2) ** 2 * 0.75
    assert chi(Ts_ref, Ts_dyn, times, w) == pytest.approx(np.sqrt(expected2), rel=1e-12)
    dG = pose_error(Ts_ref, Ts_dyn)
    np.testing.assert_allclose(dG[1, 1], [0, 0, 0, 0, 0, 0.2], atol=1e-12)  # in the ref's frame
    report = norm_report(Ts_ref, Ts_dyn, times, Weights(("a", "b"), w))
    np.testing.assert_allclose(report.position2, [0.015, 0.0], atol=1e-15)
    np.testing.assert_allclose(report.orientation2, [0.0, 0.0075], atol=1e-15)
    np.testing.assert_allclose(report.e2, [0.01, 0.02, 0.01], atol=1e-15)
    assert report.segments == ("a", "b")


def test_chi_is_invariant_to_refining_the_grid(robot):
    ref_motion, dyn_motion = step_like(robot), step_like(robot, bump_deg=4.0)
    values = []
    for dt in (0.02, 0.005):
        times = reference_grid(ref_motion, dt)
        ref = kinematic_reference(robot, ref_motion, times).Ts_world_segment
        dyn = kinematic_reference(robot, dyn_motion, times).Ts_world_segment
        values.append(float(chi(ref, dyn, times)))
    assert values[0] > 1e-3
    assert values[1] == pytest.approx(values[0], rel=0.01)


def test_squared_residuals_sum_to_chi_squared_for_a_batch(robot):
    motion = step_like(robot)
    times = np.sort(np.random.default_rng(3).uniform(0, motion.duration, 40))
    ref = kinematic_reference(robot, motion, times).Ts_world_segment
    dyn = np.stack(
        [
            kinematic_reference(robot, step_like(robot, b), times).Ts_world_segment
            for b in (1.0, -2.0, 3.0)
        ]
    )
    weights = Weights.default(robot).group("feet", 5.0, 1.0)
    r = residuals(ref, dyn, times, weights)
    assert r.shape == (3, 40 * 22 * 6)
    c = chi(ref, dyn, times, weights)
    np.testing.assert_allclose(np.sum(r**2, axis=-1), c**2, rtol=1e-12)
    one = [chi(ref, dyn[i], times, weights) for i in range(3)]
    np.testing.assert_allclose(c, one, rtol=1e-14)
    report = norm_report(ref, dyn, times, weights)
    np.testing.assert_allclose(np.sum(report.segment_chi**2, axis=-1), c**2, rtol=1e-12)
    np.testing.assert_allclose(report.e2 @ trapezoid_weights(times), c**2, rtol=1e-12)


def test_orientation_error_is_robust_near_a_half_turn():
    Ts_ref = poses(np.zeros((1, 1, 3)), np.zeros((1, 1, 3)))
    for angle in (np.pi - 1e-9, np.pi):
        Ts_dyn = poses(np.array([[[0.0, angle, 0.0]]]), np.zeros((1, 1, 3)))
        err = pose_error(Ts_ref, Ts_dyn)[0, 0, 3:]
        assert np.linalg.norm(err) == pytest.approx(angle, abs=1e-9)
        assert abs(err[1]) == pytest.approx(angle, abs=1e-9)


def test_default_weights_and_segment_groups(robot):
    w = Weights.default(robot)
    assert w.w.shape == (22, 6)
    np.testing.assert_array_equal(w.w[:, :3], 1.0)
    np.testing.assert_array_equal(w.w[:, 3:], 0.1)
    assert segment_group(robot.segment_names, "feet") == ["left_foot", "right_foot"]
    legs = segment_group(robot.segment_names, "legs")
    assert "left_thigh" in legs and "right_hip_yaw_link" in legs and "trunk" not in legs
    feet = w.only(["left_foot", "right_foot"])
    assert np.count_nonzero(feet.w.sum(axis=1)) == 2
    assert w == Weights.default(robot) and w != feet


def test_bad_weights_and_grids_are_refused(robot):
    with pytest.raises(ValueError, match="weights must be"):
        Weights(("a",), np.ones((2, 6)))
    with pytest.raises(ValueError, match=">= 0"):
        Weights(("a",), -np.ones((1, 6)))
    with pytest.raises(ValueError, match="unknown segments"):
        Weights.default(robot).with_segments(["tail"], 1.0, 1.0)
    with pytest.raises(ValueError, match="unknown segment group"):
        segment_group(robot.segment_names, "wings")
    with pytest.raises(ValueError, match="non-decreasing"):
        trapezoid_weights(np.array([0.0, 0.2, 0.1]))
    T = np.tile(np.eye(4), (3, 2, 1, 1))
    with pytest.raises(ValueError, match="samples"):
        chi(T, T, np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="must end in"):
        pose_error(T, T[:2])


def test_a_large_batch_split_over_threads_gives_the_per_simulation_values():
    rng = np.random.default_rng(5)
    n, s, b = 301, 22, 16  # 105 952 poses: above the threshold for threads
    Ts_ref = poses(0.3 * rng.normal(size=(n, s, 3)), rng.normal(size=(n, s, 3)))
    Ts_dyn = poses(
        0.3 * rng.normal(size=(2, b // 2, n, s, 3)), rng.normal(size=(2, b // 2, n, s, 3))
    )
    times = np.cumsum(rng.uniform(0.001, 0.01, n))
    c = chi(Ts_ref, Ts_dyn, times)
    r = residuals(Ts_ref, Ts_dyn, times)
    report = norm_report(Ts_ref, Ts_dyn, times)
    assert c.shape == (2, b // 2) and r.shape == (2, b // 2, n * s * 6)
    for i in range(2):
        for j in range(b // 2):
            alone = norm_report(Ts_ref, Ts_dyn[i, j], times)
            assert c[i, j] == pytest.approx(float(alone.chi), rel=1e-13)
            np.testing.assert_allclose(report.position2[i, j], alone.position2, rtol=1e-13)
            np.testing.assert_allclose(report.e2[i, j], alone.e2, rtol=1e-13)
    np.testing.assert_allclose(np.sum(r**2, axis=-1), c**2, rtol=1e-12)
