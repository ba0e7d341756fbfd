"""Robust enhancement on the real MuJoCo model: N = 1 with zero ranges is the nominal enhancer
exactly, the fall rule applies per model, the objective is the mean χ, a tiny run improves it."""

from __future__ import annotations

import numpy as np
import pytest

from engine.enhance import EnhanceSettings, Status, enhance
from engine.errors import EnhanceError
from engine.robot import load_robot
from engine.robust import RobustRanges
from engine.robust.objective import objective
from tests.jobs.procs import arm_motion

JOINTS = ("left_shoulder_roll", "right_shoulder_roll", "left_knee")
SMALL = dict(method="lm", max_iter=1, free_keyframes=(1,), free_joints=JOINTS,
             free_intervals=(), threads=2)  # fmt: skip


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def test_one_model_with_zero_ranges_is_the_nominal_enhancement_exactly(robot):
    m = arm_motion(robot)
    nominal = enhance(robot, m, EnhanceSettings(**SMALL))
    zero = RobustRanges.zero().to_dict()
    robust = enhance(robot, m, EnhanceSettings(**SMALL, robust=1, robust_ranges=zero))
    assert robust.chi_final == nominal.chi_final and robust.chi_initial == nominal.chi_initial
    assert np.array_equal(robust.motion.theta, nominal.motion.theta)
    assert [e.chi for e in robust.trace] == [e.chi for e in nominal.trace]
    assert robust.simulations == nominal.simulations and robust.status == nominal.status


def test_the_objective_is_the_mean_and_its_residuals_square_to_it():
    chi = np.array([0.01, 0.02, 0.04])
    f, s = objective(chi, 0.0)
    assert f == pytest.approx(chi.mean()) and np.sum(s**2 * chi**2) == pytest.approx(f**2)
    f, s = objective(chi, 0.5)
    assert f == pytest.approx(chi.mean() + 0.5 * chi.std())
    assert np.sum(s**2 * chi**2) == pytest.approx(f**2)


def test_a_fall_in_any_model_is_a_fall(robot):
    """Floor tilts to 40°: model 0 of seed 3 (23°) falls, so the whole start point falls."""
    m = arm_motion(robot)
    steep = {**RobustRanges.zero().to_dict(), "tilt_deg": 40.0}
    s = EnhanceSettings(**SMALL, robust=2, robust_seed=3, robust_ranges=steep)
    res = enhance(robot, m, s)
    assert res.status is Status.INITIAL_FALL and res.chi_initial == np.inf
    assert res.simulations == 2  # the start point on each of the two models
    alone = enhance(robot, m, s.replace(robust_seed=3, robust_ranges={**steep, "tilt_deg": 0.0}))
    assert alone.status is not Status.INITIAL_FALL


def test_a_tiny_robust_enhancement_lowers_the_mean_chi(robot):
    m = arm_motion(robot)
    res = enhance(robot, m, EnhanceSettings(**SMALL, robust=3, robust_seed=1))
    assert res.chi_final < res.chi_initial and res.status is not Status.INITIAL_FALL
    # one gradient: N × (free variables + 1) simulations, then the LM trial points per model
    assert res.simulations % 3 == 0 and res.simulations >= 3 * (len(JOINTS) + 1)
    with pytest.raises(EnhanceError, match=r"robust must be an integer in \[0, 512\]"):
        EnhanceSettings(robust=-1).validate()
    with pytest.raises(EnhanceError, match="robust_ranges"):
        EnhanceSettings(robust=2, robust_ranges={"kp": [2, 1]}).validate()


def test_bad_robust_settings_are_named_not_crashing():
    for kw, what in (
        ({"robust_seed": 10**5000}, "robust_seed must be a 64-bit integer"),
        ({"robust": 2, "robust_ranges": {"friction": [1, "a"]}}, "expected two numbers"),
        ({"robust_lambda": float("nan")}, "robust_lambda"),
        ({"robust": True}, "robust must be an integer"),
    ):
        with pytest.raises(EnhanceError, match=what):
            EnhanceSettings(**kw).validate()
