"""End-to-end: an imported robot (models/examples/strider.xml through `models import`) opens in
the studio in a real Chromium, with gizmos on its feet that a real mouse drag moves by IK."""

from __future__ import annotations

import numpy as np
import pytest

from engine.kinematics import key_support
from engine.robot.importer import import_robot
from engine.robot.registry import MODELS_DIR
from studio.app import start_studio
from tests.studio.test_browser import (
    CHROMIUM,
    LIGHTING,
    _drag_gizmo_axis,
    _open,
    chromium_context,
    wait_until,
)

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    data = tmp_path_factory.mktemp("data")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GAITSTUDIO_DATA", str(data))
        import_robot(MODELS_DIR / "examples" / "strider.xml", "strider")
        st = start_studio(port=0, robot="strider", demo=True, data_dir=data, lighting=LIGHTING)
        yield st
        st.stop()


@pytest.fixture(scope="module")
def page(tmp_path_factory, studio):
    for context in chromium_context(tmp_path_factory):
        yield _open(context, studio)


def test_imported_robot_opens_with_gizmos_on_its_feet(page, studio):
    s = studio.session
    assert s.robot.name == "strider" and s.robot.n_joints == 18
    assert page.get_by_text("forward step 3 cm").first.is_visible()
    studio.wait_drawn()
    for foot in ("left_foot", "right_foot"):  # each foot's gizmo sits on the foot
        np.testing.assert_allclose(
            np.asarray(studio.gizmos.handles[foot].position), s.segment_pose(foot)[:3, 3], atol=1e-6
        )
    support = key_support(s.motion, s.selected)  # keyframe 0: held on the trailing foot
    swing = "left_foot" if support == "right_foot" else "right_foot"
    T_support, T_swing = s.segment_pose(support), s.segment_pose(swing)
    version = s.version
    _drag_gizmo_axis(page, studio, swing, 0, 0.02)  # one real mouse drag, 2 cm forward
    wait_until(lambda: s.version > version, what="the drag to reach the server")
    wait_until(lambda: studio.gizmos.dragging is None, timeout_s=60, what="the end of the drag")
    gap = s.segment_pose(swing)[:3, 3] - s.segment_pose(support)[:3, 3]
    change = gap - (T_swing[:3, 3] - T_support[:3, 3])
    # Keyframe 0 is placed with the soles' midpoint at the origin, so while the mouse holds the
    # arrow 2 cm ahead the re-placed foot is pulled on: the step opens by 2–4 cm, straight ahead.
    assert 0.015 < change[0] < 0.045 and abs(change[1]) < 2e-3, change  # IK followed the gizmo
    studio.wait_drawn()
    np.testing.assert_allclose(  # and the gizmo is back on the foot it moved
        np.asarray(studio.gizmos.handles[swing].position), s.segment_pose(swing)[:3, 3], atol=1e-6
    )
