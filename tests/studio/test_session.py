"""The Session without a browser: edits, undo/redo, IK posing, hostile documents, autosave."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from engine.errors import FormatError, MotionError
from engine.gaits.step import forward_step
from engine.robot import load_robot
from studio import documents
from studio.app import initial_motion
from studio.session import Session

M = np.diag([1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def demo(robot):
    return forward_step(robot, 0.03, "left")


@pytest.fixture
def session(robot, demo, tmp_path):
    return Session(robot, demo, autosave=documents.Autosaver(tmp_path / "autosave.json"))


def test_undo_restores_exactly_and_redo_reapplies(session):
    before = session.motion
    session.select(3)
    session.set_joint("left_knee", -0.9)
    session.end_gesture()
    session.mirror("swap")
    edited = session.motion
    session.undo()
    session.undo()
    assert session.motion is before
    np.testing.assert_array_equal(session.motion.theta, before.theta)
    session.redo()
    session.redo()
    assert session.motion is edited


def test_slider_drag_is_one_undo_step(session):
    before = session.motion
    for a in np.linspace(-0.5, -0.8, 20):  # one gesture: many updates of one joint
        session.set_joint("left_knee", float(a))
    session.undo()
    assert session.motion is before


def test_set_joint_clips_to_limits_and_rejects_nan(session, robot):
    session.set_joint("left_knee", 5.0)
    j = robot.joints.index("left_knee")
    assert session.motion.theta[0, j] == robot.joints.upper[j]
    with pytest.raises(MotionError, match="finite"):
        session.set_joint("left_knee", float("nan"))


def test_keyframe_commands_select_the_new_key(session):
    n = session.motion.n_phases
    session.select(2)
    session.insert_after()
    assert session.motion.n_phases == n + 1 and session.selected == 3
    session.delete()
    assert session.motion.n_phases == n and session.selected == 2
    session.duplicate()
    np.testing.assert_array_equal(session.motion.theta[3], session.motion.theta[2])


def test_dragging_the_left_foot_2cm_forward_keeps_the_right_foot(session):
    k = 2  # the left foot swings; the right foot supports
    session.select(k)
    assert session.motion.support[k - 1] == "right_foot"
    T_left, T_right = session.segment_pose("left_foot"), session.segment_pose("right_foot")
    target = T_left.copy()
    target[0, 3] += 0.02
    result = session.pose_segment("left_foot", target)
    assert result.reached
    np.testing.assert_allclose(session.segment_pose("left_foot")[:3, 3], target[:3, 3], atol=1e-3)
    np.testing.assert_allclose(session.segment_pose("right_foot")[:3, 3], T_right[:3, 3], atol=1e-3)


def test_unreachable_target_stops_with_a_notice(session):
    session.select(2)
    target = session.segment_pose("left_foot")
    target[0, 3] += 0.5  # half a metre: beyond the leg
    result = session.pose_segment("left_foot", target)
    assert not result.reached and session.view().ik_notice
    q = session.motion.theta[2]
    assert np.all(q >= session.robot.joints.lower - 1e-9)
    assert np.all(q <= session.robot.joints.upper + 1e-9)


def test_dragging_the_support_foot_is_refused_and_changes_nothing(session):
    session.select(2)
    before = session.motion
    with pytest.raises(MotionError, match="right_foot supports keyframe 2"):
        session.pose_segment("right_foot", session.segment_pose("right_foot"))
    assert session.motion is before


def test_hands_and_trunk_follow_their_gizmos(session):
    session.select(2)
    for segment in ("trunk", "left_forearm", "right_forearm"):
        target = session.segment_pose(segment)
        target[0, 3] += 0.01
        assert session.pose_segment(segment, target).reached
        np.testing.assert_allclose(session.segment_pose(segment)[:3, 3], target[:3, 3], atol=1e-3)


def test_mirror_left_to_right_gives_the_symmetric_pose(session, robot):
    session.select(3)
    session.set_joint("head_yaw", 0.0)
    session.mirror("left_to_right")
    Ts = robot.segment_poses(session.motion.theta[3])
    for name in ("foot", "shank", "forearm"):
        left, right = robot.segment_index(f"left_{name}"), robot.segment_index(f"right_{name}")
        np.testing.assert_allclose(Ts[right, :3, 3], M @ Ts[left, :3, 3], atol=1e-12)


def test_copy_paste_and_home(session, robot):
    session.select(3)
    session.copy_pose()
    session.select(1)
    session.paste_pose()
    np.testing.assert_array_equal(session.motion.theta[1], session.motion.theta[3])
    session.reset_to_home()
    np.testing.assert_array_equal(session.motion.theta[1], robot.joints.home)


def test_save_and_open_round_trip(session):
    data = session.save_bytes()
    session.set_joint("right_knee", 0.7)
    session.open_bytes(data, "saved.json")
    np.testing.assert_allclose(session.motion.theta, documents.parse(data, session.robot).theta)
    assert documents.dump(session.motion) == data


def _bad_documents(good: bytes) -> dict[str, bytes]:
    doc = json.loads(good)
    wrong = dict(doc, keyframes="many")
    nan = json.loads(good)
    nan["keyframes"][1]["angles"]["left_knee"] = "NaN"
    text_nan = good.replace(b'"tau": 0.6', b'"tau": NaN', 1)
    far = json.loads(good)
    far["keyframes"][2]["angles"]["left_knee"] = 400.0
    return {
        "not JSON": b"\x89PNG\r\n\x1a\n not a motion",
        "wrong schema": json.dumps(wrong).encode(),
        "a list": b"[1, 2, 3]",
        "huge": b" " * (documents.MAX_UPLOAD_BYTES + 1),
        "NaN literal": text_nan,
        "NaN string": json.dumps(nan).encode(),
        "out of limits": json.dumps(far).encode(),
    }


def test_hostile_uploads_raise_and_leave_the_document_untouched(session):
    before, version = session.motion, session.version
    cases = _bad_documents(session.save_bytes())
    assert b"NaN" in cases["NaN literal"]
    for label, data in cases.items():
        with pytest.raises(FormatError) as info:
            session.open_bytes(data, f"{label}.json")
        assert f"{label}.json" in str(info.value), label
        assert session.motion is before and session.version == version, label


def test_autosave_writes_the_latest_motion_atomically(session, tmp_path):
    session.set_joint("right_knee", 0.5)
    session.flush_autosave()
    path = tmp_path / "autosave.json"
    deadline = time.monotonic() + 5
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    saved = documents.parse(path.read_bytes(), session.robot)
    np.testing.assert_allclose(saved.theta, session.motion.theta, atol=1e-9)
    assert not list(tmp_path.glob(".autosave.json.*"))  # no temporary left behind


def test_serving_without_a_file_reopens_the_autosave(session, robot, tmp_path):

    session.set_joint("left_knee", -1.0)
    session.flush_autosave()
    reopened = initial_motion(robot, None, False, tmp_path / "autosave.json")
    np.testing.assert_allclose(reopened.drawn.theta, session.motion.theta, atol=1e-9)
    fresh = initial_motion(robot, None, False, tmp_path / "none.json")
    np.testing.assert_array_equal(fresh.theta[0], robot.joints.home)
