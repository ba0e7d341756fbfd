"""Keyframe refinement: same targets at every time, same χ, more free keyframes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.enhance import EnhanceSettings, enhance
from engine.enhance.backend import SimBatch
from engine.enhance.driver import make_reference
from engine.enhance.local_backend import LocalBackend
from engine.enhance.refine import subdivide
from engine.errors import EnhanceError
from engine.kinematics.reference import kinematic_reference
from engine.motion import CUBIC, Motion, interpolate
from engine.norm import Weights
from engine.robot import load_robot

ARM, KNEE = "left_shoulder_pitch", "left_knee"


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def arm_motion(robot) -> Motion:
    """Two phases of 0.3 and 0.4 s: raise the left arm and bend the left knee, then home."""
    names = robot.joints.names
    th = np.tile(robot.joints.home, (3, 1))
    th[1, names.index(ARM)] += 0.8
    th[1, names.index(KNEE)] += 0.2
    return Motion(robot.name, names, th, [0.3, 0.4], ("left_foot", "right_foot"))


def test_subdivide_keeps_the_targets_at_every_time_and_the_authored_keyframes(robot):
    m = arm_motion(robot)
    r = subdivide(m, 3)
    assert (
        r.theta.shape == (7, m.n_joints) and r.support == ("left_foot",) * 3 + ("right_foot",) * 3
    )
    np.testing.assert_allclose(r.tau, [0.1] * 3 + [0.4 / 3] * 3, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r.theta[[0, 3, 6]], m.theta)  # exactly, not up to rounding
    np.testing.assert_allclose(r.theta[1], m.theta[0] + (m.theta[1] - m.theta[0]) / 3, atol=1e-15)
    t = np.linspace(0.0, m.duration, 351)
    np.testing.assert_allclose(interpolate(r, t), interpolate(m, t), rtol=0, atol=1e-12)
    ref_m = kinematic_reference(robot, m, t)
    ref_r = kinematic_reference(robot, r, t)
    np.testing.assert_allclose(ref_r.Ts_world_segment, ref_m.Ts_world_segment, atol=1e-12)
    assert subdivide(m, 1) is m


@pytest.mark.parametrize("parts", [0, -2, 1.5, True])
def test_subdivide_rejects_a_bad_number_of_parts(robot, parts):
    with pytest.raises(EnhanceError, match="subdivide"):
        subdivide(arm_motion(robot), parts)
    with pytest.raises(EnhanceError, match="subdivide"):
        EnhanceSettings(subdivide=parts).validate()


def test_subdivide_refuses_a_cubic_motion(robot):
    m = dataclasses.replace(arm_motion(robot), order=CUBIC)
    with pytest.raises(EnhanceError, match="order 1"):
        subdivide(m, 2)


def test_enhance_on_the_refined_motion_scores_against_the_authored_reference(robot):
    m = arm_motion(robot)
    s = EnhanceSettings(max_iter=2, subdivide=2, free_joints=(ARM, KNEE), free_intervals=(),
                        threads=2)  # fmt: skip
    res = enhance(robot, m, s)
    assert res.motion.n_phases == 4 and res.motion.support == subdivide(m, 2).support
    np.testing.assert_array_equal(res.motion.theta[[0, 4]], m.theta[[0, 2]])  # ends fixed
    sim, ref = make_reference(robot, m, s)
    bench = LocalBackend()
    w = Weights.default(robot)
    before = bench.evaluate(robot, SimBatch((m,), ref, w, sim)).chi[0]
    after = bench.evaluate(robot, SimBatch((res.motion,), ref, w, sim)).chi[0]
    assert res.chi_initial == pytest.approx(before, rel=1e-12)  # refining alone changes nothing
    assert after == res.chi_final < res.chi_initial
    # a start with the authored phases is refined too; the refined best motion is accepted as is
    again = enhance(robot, m, s.replace(max_iter=0), start=res.motion)
    assert again.chi_initial == res.chi_final
