"""Gaits beyond one step: valid motions that go where they say; mirror and reverse undo
themselves; a 4-step walk stands in the nominal model (one simulation, engine.measure)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine import motion_edit as edit
from engine.errors import MotionError
from engine.gaits.walk import side_step, turn, walk
from engine.kinematics.placement import sole_poses
from engine.kinematics.reference import kinematic_reference
from engine.measure import measure_model, measure_motion
from engine.motion import validate_motion
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def gaits(robot):
    return {
        "walk": walk(robot, 4, 0.03),
        "turn": turn(robot, 30.0),
        "side": side_step(robot, 0.02, foot="right"),
    }


def _end_soles(robot, motion):
    """Each sole's (start, end) world pose (4, 4) [m] played kinematically."""
    soles = sole_poses(robot, kinematic_reference(robot, motion, motion.times).Ts_world_segment)
    return {name: (T[0], T[-1]) for name, T in soles.items()}


def test_generated_gaits_are_valid_home_to_home(robot, gaits):
    for name, m in gaits.items():
        validate_motion(m, robot)
        np.testing.assert_array_equal(m.theta[0], robot.joints.home, err_msg=name)
        np.testing.assert_array_equal(m.theta[-1], robot.joints.home, err_msg=name)
        assert m.meta["loop"] is True
    w = gaits["walk"]
    assert w.n_phases == 5 * 4 + 1  # 4 steps + the rear foot alongside, 4 phases each; home
    assert w.support[:4] == ("right_foot",) * 4 and w.support[4:8] == ("left_foot",) * 4


def test_walk_turn_and_side_step_go_where_they_say(robot, gaits):
    for start, end in _end_soles(robot, gaits["walk"]).values():
        assert end[0, 3] - start[0, 3] == pytest.approx(0.12, abs=5e-4)  # 4 × 3 cm
        assert end[1, 3] == pytest.approx(start[1, 3], abs=5e-4)
    for start, end in _end_soles(robot, gaits["turn"]).values():
        yaw = math.degrees(math.atan2(end[1, 0], end[0, 0]) - math.atan2(start[1, 0], start[0, 0]))
        assert yaw == pytest.approx(30.0, abs=0.05)  # counter-clockwise positive
    for start, end in _end_soles(robot, gaits["side"]).values():
        assert end[1, 3] - start[1, 3] == pytest.approx(-0.02, abs=5e-4)  # to the right
        assert end[0, 3] == pytest.approx(start[0, 3], abs=5e-4)


def test_mirror_twice_and_reverse_twice_are_the_identity(robot, gaits):
    mirror_map = edit.MirrorMap.from_robot(robot)
    for m in gaits.values():
        mirrored = edit.mirror_motion(m, mirror_map)
        assert mirrored != m
        validate_motion(mirrored, robot)
        assert edit.mirror_motion(mirrored, mirror_map) == m
        reversed_ = edit.reverse_motion(m)
        validate_motion(reversed_, robot)
        assert reversed_.support == m.support[::-1]
        np.testing.assert_array_equal(reversed_.tau, m.tau[::-1])
        assert edit.reverse_motion(reversed_) == m
    left = _end_soles(robot, edit.mirror_motion(gaits["side"], mirror_map))
    for start, end in left.values():
        assert end[1, 3] - start[1, 3] == pytest.approx(0.02, abs=5e-4)  # now to the left


def test_a_four_step_walk_stands_in_the_nominal_model(robot, gaits):
    m = measure_motion(measure_model(robot), gaits["walk"])
    assert not m.fell, m.fall_reason
    for foot in m.feet.values():
        assert foot.position_error < 0.01 and abs(foot.yaw_error_deg) < 3.0


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (lambda r: walk(r, 0, 0.03), "steps must be"),
        (lambda r: walk(r, 2, float("nan")), "step length must be"),
        (lambda r: walk(r, 2, 0.03, width=0.05), "width must be more than a sole"),
        (lambda r: walk(r, 2, 0.03, phase_time=0.0), "phase time must be"),
        (lambda r: walk(r, 2, 0.09), "IK cannot reach keyframe"),
        (lambda r: turn(r, 0.0), "must not be 0"),
        (lambda r: turn(r, 200.0), "turn angle must be"),
        (lambda r: side_step(r, 0.02, foot="up"), "'left' or 'right'"),
    ],
)
def test_impossible_settings_are_refused_clearly(robot, make, expected):
    with pytest.raises(MotionError, match=expected):
        make(robot)


def test_a_robot_without_hip_yaw_cannot_turn():
    with pytest.raises(MotionError, match="no hip yaw"):
        turn(load_robot("khr1"), 20.0)
