"""Undo you can trust, at the session: one gesture = one step however long it lasts, an edit after
an undo is its own step, a gesture that changes nothing is no step, the history list and going
to a point of it, and the overlays' epoch (New / Open / Accept)."""

from __future__ import annotations

import pytest

from engine.gaits.step import forward_step
from engine.robot import load_robot
from studio.history import COALESCE_S, History
from studio.panels.history import history_rows
from studio.session import Session


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture
def session(robot):
    return Session(robot, forward_step(robot, 0.03, "left"))


def test_a_held_gesture_is_one_step_however_long_and_ends_explicitly():
    h: History[str] = History()
    h.record("s0", "drag", ("drag", 1), now=0.0, held=True)
    h.record("s1", "drag", ("drag", 1), now=10 * COALESCE_S, held=True)  # a long pause mid-drag
    assert h.labels == (["drag"], [])
    h.break_group()  # the drag's end
    h.record("s2", "drag", ("drag", 1), now=10 * COALESCE_S + 0.1, held=True)
    assert h.labels == (["drag", "drag"], [])
    h.record("s3", "slider", ("joint", 0), now=0.0)
    h.record("s4", "slider", ("joint", 0), now=COALESCE_S + 1.0)  # an unheld group times out
    assert len(h.labels[0]) == 4


def test_an_edit_after_an_undo_is_its_own_step(session):
    s = session
    s.select(2)
    start = s.motion
    s.set_joint("left_knee", -0.5)
    s.end_gesture()
    s.set_joint("right_knee", 0.5)
    after_first = s.history()
    s.undo()
    s.set_joint("left_knee", -0.7)  # same joint as the step below: must not join it
    assert s.history() == (["left knee -28.6°", "left knee -40.1°"], [])
    s.undo()
    s.undo()
    assert s.motion is start
    assert after_first == (["left knee -28.6°", "right knee 28.6°"], [])


def test_a_gesture_that_changes_nothing_is_no_step(session):
    s = session
    value = float(s.motion.theta[0, s.robot.joints.index("left_knee")])
    s.set_joint("left_knee", value)  # a slider's echo of the value it shows
    assert s.history() == ([], []) and not s.view().can_undo


def test_going_to_a_point_of_the_list_and_back(session):
    s = session
    states = [s.save_bytes()]
    for k, name in enumerate(("left_elbow", "right_elbow", "head_yaw")):
        s.set_joint(name, 0.1 * (k + 1))
        s.end_gesture()
        states.append(s.save_bytes())
    s.go_to(1)
    assert s.save_bytes() == states[1] and s.history() == (
        ["left elbow 5.7°"],
        ["right elbow 11.5°", "head yaw 17.2°"],
    )
    s.redo()
    assert s.save_bytes() == states[2]
    s.go_to(3)
    assert s.save_bytes() == states[3]
    s.go_to(0)
    assert s.save_bytes() == states[0]
    rows = history_rows(*map(tuple, s.history()))
    assert rows[0] == (0, "▶ 0. start", "now") and rows[-1][2] == "undone"


def test_new_open_and_accept_count_as_document_replacements(session, robot):
    s = session
    e = s.epoch
    s.set_joint("left_knee", -0.4)
    assert s.epoch == e
    s.new()
    assert s.epoch == e + 1 and s.view().epoch == e + 1
    s.open_bytes(s.save_bytes(), "again.json")
    assert s.epoch == e + 2
    assert s.history()[0][-2:] == ["new document", "open again.json"]
