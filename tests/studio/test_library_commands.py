"""The studio's library and generator commands over a real Session: open, edit, open another
(the edit is saved back, nothing lost), rename the open one, delete and restore; generate a walk,
mirror and reverse the whole motion, each one undoable step."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import LibraryError, MotionError
from engine.gaits.walk import MAX_STEPS
from engine.library import Library
from engine.robot import load_robot
from studio import documents
from studio.library_commands import GaitRequest, LibraryCommands
from studio.session import Session


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture
def commands(robot, tmp_path):
    return LibraryCommands(Session(robot, documents.new_motion(robot)), Library(tmp_path / "lib"))


def test_open_edit_open_another_saves_the_edit_back(commands, robot):
    s, lib = commands.session, commands.library
    commands.new("a")
    commands.new("b")
    commands.open("a")
    assert commands.current == "a" and s.motion.name == "a"
    j = robot.joints.index("left_knee")
    s.set_joint("left_knee", -0.5)
    commands.open("b")  # the edit of "a" is saved back first
    assert lib.open("a").drawn.theta[0, j] == pytest.approx(-0.5)
    commands.rename("b", "c")
    s.set_joint("left_knee", -0.25)
    commands.duplicate("a", "d")  # saves the open "c" back too
    assert lib.open("c").drawn.theta[0, j] == pytest.approx(-0.25)
    commands.delete("c")
    assert commands.current is None and lib.names() == ["a", "d"]
    assert commands.restore_last() == "c" and lib.names() == ["a", "c", "d"]
    commands.set_slot("a", 3)
    with pytest.raises(LibraryError, match="slot 3 is taken"):
        commands.set_slot("d", 3)
    with pytest.raises(LibraryError, match="exists"):
        commands.new("A")


def test_generate_a_walk_then_mirror_and_reverse_each_undoable(commands, robot):
    s = commands.session
    commands.generate(GaitRequest("walk", steps=2, length=0.02, foot="right"))
    walk = s.motion
    assert walk.n_phases == 13 and walk.support[0] == "left_foot"
    commands.mirror()
    assert s.motion.support[0] == "right_foot" and "(mirrored)" in s.motion.name
    commands.reverse()
    np.testing.assert_array_equal(s.motion.tau, walk.tau[::-1])
    s.undo()
    s.undo()
    assert s.motion == walk
    with pytest.raises(MotionError, match="steps must be"):
        commands.generate(GaitRequest("walk", steps=MAX_STEPS + 1))
    assert s.motion == walk  # a refused generation changes nothing
