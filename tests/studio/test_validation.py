"""The server-side checks of studio/validation.py as the session's commands and the Enhance
panel use them: the same limits as the widgets, index lists bounded before expansion, finite
numbers, the engine's budgets on every edit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.budgets import limits_of
from engine.errors import EnhanceError, MotionError
from engine.gaits.step import forward_step
from engine.robot import load_robot
from studio import validation
from studio.app import start_studio
from studio.panels.enhance import EnhancePanel, settings_from_form
from studio.session import Session

FORM = {
    "method": "lm", "max_iter": 20, "time_limit": 0.0, "free_keyframes": "", "limb": "all",
    "joints": "", "free_intervals": "", "feet_weight": 1.0, "head_weight": 1.0,
    "export_aware": False, "ftol": 1e-4, "subdivide": 1,
}  # fmt: skip


@pytest.fixture(scope="module")
def robot():

    return load_robot("khr1-21")


@pytest.fixture
def session(robot):

    return Session(robot, forward_step(robot, 0.03, "left"))


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("max_iter", 100_000, r"max_iter must be a whole number in \[0, 500\], got 100000"),
        ("max_iter", 2.5, "whole number"),
        ("max_iter", math.nan, "max_iter"),
        ("time_limit", math.inf, "time_limit"),
        ("feet_weight", 1e308, "feet_weight"),
        ("ftol", -1.0, "ftol"),
        ("subdivide", 9, "subdivide"),
        ("method", "bfgs", "method must be one of"),
        ("free_keyframes", "1-5000000", "5000000 is beyond the motion's last index 4"),
        ("free_keyframes", "1" * 5000, "longer than 4096"),
        ("free_intervals", "3-1", "runs backwards"),
        ("free_keyframes", "1,x", "'x' is not an index"),
    ],
)
def test_the_enhance_form_is_refused_beyond_the_widgets_limits(robot, field, value, message):
    with pytest.raises(EnhanceError, match=message):
        settings_from_form(robot, {**FORM, field: value}, n_phases=4)


def test_a_good_form_still_gives_its_settings(robot):
    out = settings_from_form(robot, {**FORM, "free_keyframes": "1, 3-4", "max_iter": 500}, 4)
    assert out["free_keyframes"] == [1, 3, 4] and out["max_iter"] == 500


def test_the_server_limits_are_the_widgets_limits(tmp_path):

    st = start_studio(port=0, demo=True, data_dir=tmp_path)
    try:
        e = st.sidebar[EnhancePanel]
        for name, (low, high, _) in validation.ENHANCE_FIELDS.items():
            widget = getattr(e, name)
            assert widget.min == low, name
            assert widget.max == high, name  # the widgets take their bounds from the server's
        assert e.max_iter.max == 500 and e.subdivide.max == 8
        assert tuple(e.method.options) == validation.ENHANCE_CHOICES["method"]
    finally:
        st.stop()


def test_session_commands_refuse_what_no_widget_sends(session, robot):
    before, version = session.motion, session.version
    for bad in (
        lambda: session.select(10**9),
        lambda: session.select(1.5),
        lambda: session.set_tau(0, 20_000.0),
        lambda: session.set_tau(0, math.nan),
        lambda: session.set_tau(99, 0.5),
        lambda: session.set_joint("no_such_joint", 0.1),
        lambda: session.set_joint("left_knee", "0.1"),
        lambda: session.set_support(0, "../../etc/passwd"),
        lambda: session.set_pose(np.zeros(3)),
        lambda: session.set_pose(np.full(len(robot.joints.names), np.nan)),
        lambda: session.move(1.5),
        lambda: session.pose_segment("left_foot", np.full((4, 4), np.nan)),
        lambda: session.pose_segment("left_foot", np.eye(4) * 1e6),
        lambda: session.pose_segment("base_link", np.eye(4)),
    ):
        with pytest.raises(MotionError):
            bad()
    assert session.motion is before and session.version == version


def test_edits_stay_within_the_engines_budgets(session):

    tau_max = limits_of(session.robot).duration_max_s
    session.select(0)
    with pytest.raises(MotionError, match="duration"):
        for _ in range(int(tau_max / 10.0) + 2):
            session.insert_after()
            session.set_tau(session.selected - 1, 10.0)
    assert session.motion.duration <= tau_max
