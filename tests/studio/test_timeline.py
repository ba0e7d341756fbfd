"""The timeline's retime command and lanes, the page title and the Pose panel's numbers (issue
#15), without a browser (tests/studio/test_browser_timeline.py drives them in Chromium)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from engine.errors import MotionError
from engine.gaits.step import forward_step
from engine.robot import load_robot
from studio.app import page_title, title_html
from studio.panels.joints import display_signs, joint_label
from studio.panels.timeline import W, axis_end, strip_html
from studio.session import Session
from studio.timeline_edit import TAU_MIN_S, RetimeGestures, retime, retimed, select_clicked


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture
def session(robot):
    return Session(robot, forward_step(robot, 0.03, "left"))


def test_retime_moves_one_keyframe_and_a_drag_is_one_undo_step(session):
    before = session.motion
    gestures = RetimeGestures()
    for t in (2.0, 2.05, 2.1, 2.2):  # one drag of keyframe 4 (at 1.9 s)
        retime(session, 4, t, gestures.group(session, 4))
        gestures.done(session, 4)
    m = session.motion
    assert session.selected == 4 and m.times[4] == pytest.approx(2.2)
    assert m.tau[3] == pytest.approx(before.tau[3] + 0.3)  # the neighbouring τ change
    assert m.tau[4] == pytest.approx(before.tau[4] - 0.3)
    np.testing.assert_array_equal(np.delete(m.times, 4), np.delete(before.times, 4))
    session.undo()
    assert session.motion is before
    # a second drag (after another change) is its own step; clipped short of the neighbours
    retime(session, 4, 99.0, gestures.group(session, 4))
    assert session.motion.times[4] == pytest.approx(before.times[5] - TAU_MIN_S)
    retime(session, 8, 5.0, gestures.group(session, 8))  # the last: the duration grows
    assert session.motion.duration == pytest.approx(5.0)
    session.undo()
    session.undo()
    assert session.motion is before
    with pytest.raises(MotionError, match="keyframe 0 is the start"):
        retimed(before, 0, 0.3)
    with pytest.raises(MotionError, match="finite"):
        retime(session, 3, float("nan"))


def test_the_lanes_span_the_drawn_duration_with_support_bands(session):
    v = session.view()
    end = axis_end(v.motion.duration)
    assert v.motion.duration == pytest.approx(4.3) and end == pytest.approx(5.4)
    text = strip_html(v, end)
    assert "T = 4.30 s" in text and "4.60" not in text  # not the simulation's settle grid
    bands = re.findall(r"<rect x=\"([\d.]+)\" y=\"2\" width=\"([\d.]+)\"[^>]*fill=\"(#\w+)\"", text)
    assert len(bands) == v.motion.n_phases
    colours = {"#2f6fd6": "left_foot", "#e07b1a": "right_foot"}
    assert [colours[c] for _, _, c in bands] == list(v.motion.support)
    for (x, _, _), t in zip(bands, v.motion.times[:-1], strict=True):
        assert float(x) == pytest.approx(W * t / end, abs=0.06)
    x0 = W * v.motion.times[v.selected] / end
    assert f'x1="{x0:.1f}" y1="0" x2="{x0:.1f}" y2="60" stroke="#111"' in text  # selected key
    assert "no program" in text and "not simulated" in text


def test_a_keyframe_click_selects_it_and_a_bad_one_is_ignored(session, caplog):
    before = session.motion
    assert select_clicked(session, "3 17") == 3 and session.selected == 3
    K = before.n_phases
    bad = [f"{K + 1} 18", "-1 19", "3", "3 x", "3 19 ; 5 1", "\uff15 20", " 5 21", 5, None, b"5 1"]
    for value in bad:  # beyond the motion, not "k n", not text: ignored with a log line
        version = session.version
        assert select_clicked(session, value) is None
        assert session.selected == 3 and session.version == version
    assert len([r for r in caplog.records if "keyframe click ignored" in r.message]) == len(bad)
    assert select_clicked(session, "0 22") == 0 and session.motion is before  # no edit


def test_the_strip_marks_each_keyframe_for_the_pages_hook(session):
    session.select(2)
    v = session.view()
    end = axis_end(v.motion.duration)
    text = strip_html(v, end, hook=('k"<', "c"))
    assert 'data-gs-keys="k&quot;&lt;" data-gs-click="c"' in text  # escaped into attributes
    assert "nth-child(3 of .multi-slider-thumb)" in text  # the selected handle's ring
    zones = re.findall(r'<rect data-gs-key="(\d+)" x="([\d.]+)" y="0" width="([\d.]+)"', text)
    assert [int(k) for k, _, _ in zones] == list(range(v.motion.n_phases + 1))
    for (k, x, w), t in zip(zones, v.motion.times, strict=True):  # around its line, no overlap
        assert float(x) <= W * t / end + 0.1 <= float(x) + float(w) + 0.2, k
    edges = [(float(x), float(x) + float(w)) for _, x, w in zones]
    assert all(a[1] <= b[0] + 0.1 for a, b in zip(edges, edges[1:], strict=False))
    assert "data-gs-keys" not in strip_html(v, end)  # no hook: no attributes


def test_the_page_title_names_the_motion_safely():
    assert page_title("walk 4") == "gaitstudio — walk 4"
    assert page_title("") == "gaitstudio — untitled"
    hostile = title_html(page_title('x" onload="alert(1)</title><script>'))
    assert hostile.count('"') == 8 and "<script>" not in hostile  # stays inside its attribute


def test_mirrored_joints_read_the_same_on_both_sides(session, robot):
    assert joint_label("left_hip_pitch") == "Left hip pitch"
    assert joint_label("head_yaw") == "Head yaw"
    session.select(3)
    session.set_joint("left_knee", np.radians(-50.0))
    session.set_joint("left_hip_roll", np.radians(-7.5))
    session.mirror("left_to_right")
    shown = display_signs(robot) * np.degrees(session.motion.theta[3])
    names = robot.joints.names
    for j, name in enumerate(names):
        if name.startswith("left_"):
            assert shown[names.index("right_" + name[5:])] == pytest.approx(shown[j], abs=1e-9)
    knee = names.index("right_knee")
    assert display_signs(robot)[knee] == -1.0 and np.degrees(robot.joints.upper[knee]) > 0
