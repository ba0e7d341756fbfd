"""The workspace's clarity, without a browser: the IK stop for *CoM over support* as the studio
shows it, the NaN refusal saying where, gizmos sized to the robot and one limb shown, camera
presets, the camera file, the ghost's colour against the robot, the legend."""

from __future__ import annotations

import colorsys
import dataclasses
import json

import numpy as np
import pytest
import viser

from engine.errors import MotionError
from engine.gaits.step import forward_step
from engine.ik.balance import inside, sole_polygon
from engine.kinematics import com_world
from engine.robot import load_robot
from studio import documents
from studio.camera import PRESETS, _load, preset_pose, robot_height, studio_legend
from studio.gizmos import GIZMO_SCALE, Gizmos
from studio.panels.compare import ENHANCED_COLOR
from studio.panels.dynamics import GHOST_COLOR
from studio.scene import ROBOT_COLOR, SUPPORT_COLOR
from studio.session import Session


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def test_a_long_gizmo_drag_keeps_the_com_over_the_support_and_says_so(robot):
    s = Session(robot, forward_step(robot, 0.03, "left"))
    s.select(2)  # the right foot supports, the left swings
    support = s.motion.support[1]
    T = s.segment_pose("left_foot")
    T[:3, 3] += (0.0, 0.15, 0.02)  # far out sideways: the soft balance task alone lets go
    s.ik_com = True
    s.pose_segment("left_foot", T)
    v = s.view()
    Ts = v.Ts_world_key[2]
    polygon = sole_polygon(robot, support, Ts[robot.segment_index(support)])
    assert inside(polygon, com_world(robot, Ts)[:2])
    assert "CoM over support: stopped at" in v.ik_notice


def test_a_nan_is_refused_saying_where(robot):
    m = forward_step(robot, 0.03, "left")
    theta = m.theta.copy()
    theta[3, robot.joints.index("left_knee")] = np.nan
    with pytest.raises(MotionError, match="keyframe 3, joint left_knee: nan is not finite"):
        documents.check_for_robot(dataclasses.replace(m, theta=theta), robot)


def test_ghost_and_enhanced_colours_stand_out_from_the_robot():
    def hue(c):
        return colorsys.rgb_to_hsv(*(v / 255 for v in c))[0]

    for c in (GHOST_COLOR, ENHANCED_COLOR):
        for robot_c in (ROBOT_COLOR, SUPPORT_COLOR):
            d = abs(hue(c) - hue(robot_c))
            assert min(d, 1 - d) > 0.15, (c, robot_c)  # > 54° apart on the colour wheel
    legend = studio_legend()
    assert f"rgb{GHOST_COLOR}" in legend and "ghost" in legend and "enhanced" in legend


def test_camera_presets_face_the_robot_and_the_saved_camera_is_checked(robot, tmp_path):
    h = robot_height(robot)
    assert 0.2 < h < 0.4
    looks = {}
    for name in PRESETS:
        position, look = preset_pose(name, np.zeros(3), h)
        looks[name] = (position - look) / np.linalg.norm(position - look)
    assert looks["Front"][0] > 0.9 and looks["Side"][1] < -0.9 and looks["Top"][2] > 0.9
    path = tmp_path / "camera.json"
    path.write_text(json.dumps({"position": [1, 2, 3], "look_at": [0, 0, 0], "up": [0, 0, 1]}))
    assert _load(path)["position"] == [1, 2, 3]
    path.write_text(json.dumps({"position": [1, 2], "look_at": [0, 0, 0], "up": [0, 0, 1]}))
    assert _load(path) is None  # a damaged file is ignored (logged), the default camera stays


def test_gizmos_are_sized_to_the_robot_and_one_limb_is_shown(robot):
    server = viser.ViserServer(port=0, verbose=False)
    try:
        gizmos = Gizmos(server, Session(robot, forward_step(robot, 0.03, "left")), lambda: None)
        assert gizmos.scale == pytest.approx(GIZMO_SCALE * robot_height(robot))
        assert 0.03 < gizmos.scale < 0.07  # [m] on a 27 cm robot (was 0.06 whatever its size)
        gizmos.set_visible(True, "right_foot")
        assert [n for n, h in gizmos.handles.items() if h.visible] == ["right_foot"]
        gizmos.set_visible(True, "all")
        assert all(h.visible for h in gizmos.handles.values())
        gizmos.set_visible(False, "all")  # the playhead is shown: none
        assert not any(h.visible for h in gizmos.handles.values())
        # a hidden gizmo is not posed while hidden (a drag's events skip it) but lands on its
        # segment when it is shown
        session = Session(robot, forward_step(robot, 0.03, "left"))
        gizmos = Gizmos(server, session, lambda: None)
        gizmos.set_visible(True, "left_foot")
        gizmos.show(session.view())
        right = gizmos.handles["right_foot"]
        T_right = session.segment_pose("right_foot")
        assert not np.allclose(right.position, T_right[:3, 3])
        np.testing.assert_allclose(gizmos.handles["left_foot"].position,
                                   session.segment_pose("left_foot")[:3, 3])  # fmt: skip
        gizmos.set_visible(True, "right_foot")
        np.testing.assert_allclose(right.position, T_right[:3, 3])
    finally:
        server.stop()
