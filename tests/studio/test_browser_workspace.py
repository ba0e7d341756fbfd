"""End-to-end in Chromium: the animator's workspace — undo you can trust (ten edits mixing the
keyboard, wherever the focus is, the buttons and the history list, the document checked after
each), camera presets and a camera that survives a reload, the ghost's colour over the robot, and
a refused file's notices."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from PIL import Image

from studio.app import start_studio
from studio.camera import preset_pose
from studio.panels.dynamics import DynamicsPanel
from studio.panels.joints import limb_of
from tests.studio.test_browser import (
    ARTIFACTS,
    CHROMIUM,
    LIGHTING,
    _open,
    chromium_context,
    click,
    shown_angle,
    slider_input,
    wait_until,
)
from tests.studio.test_browser_jobs import shot

SCENE_WIDTH_PX = 1000  # of the 1400 px page: the 3D view left of the sidebar

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    data = tmp_path_factory.mktemp("data")
    st = start_studio(port=0, demo=True, data_dir=data, lighting=LIGHTING)
    st.data_dir = data
    yield st
    st.stop()


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory, height=1000)


@pytest.fixture(scope="module")
def page(context, studio):
    return _open(context, studio)


def _type(page, label: str, text: str, enter: bool = True) -> None:
    """Type ``text`` (a joint's angle in the model's convention) into the number box of slider
    ``label``, key by key (each key sends), as the Pose panel shows it (right side mirrored)."""
    text = f"{shown_angle(label, float(text)):g}"
    box = slider_input(page, label)
    if not box.is_visible():  # a collapsed limb folder (arms, head): open it
        page.get_by_text(limb_of(label), exact=True).first.click()
        box.wait_for(state="visible", timeout=5_000)
    box.click()
    box.press("Control+a")
    box.press_sequentially(text, delay=60)
    if enter:
        box.press("Enter")


def test_ten_edits_mixing_keyboard_button_and_list_undo(page, studio):
    s = studio.session
    doc = s.save_bytes
    states = [doc()]  # states[i]: the document after i steps of the history list

    def expect(point: int, what: str) -> None:
        wait_until(lambda: doc() == states[point], timeout_s=30, what=what)
        wait_until(lambda: len(s.history()[0]) == point, 10, f"{what}: step count ({s.history()})")
        studio.wait_drawn()

    def edit(what: str, act) -> None:
        n, before = len(s.history()[0]), doc()
        act()
        wait_until(lambda: doc() != before, timeout_s=30, what=what)
        time.sleep(0.4)  # the gesture's end (Enter, release) reaches the server
        del states[n + 1 :]
        states.append(doc())
        expect(n + 1, what)

    # 1, 2: two typed values, each one step however many keys sent it
    edit("typed left knee", lambda: _type(page, "left_knee", "-35"))
    edit("typed right knee", lambda: _type(page, "right_knee", "42.5"))
    assert np.isclose(np.degrees(s.motion.theta[0, s.robot.joints.index("right_knee")]), 42.5)
    # 3: Ctrl+Z with the focus still in the number box undoes the studio's edit (not the text)
    slider_input(page, "right_knee").click()
    page.keyboard.press("Control+z")
    expect(1, "Ctrl+Z in a number box")
    assert s.history()[1] == ["right knee 42.5°"]
    # 4: the Undo button
    click(page, "Undo")
    expect(0, "the Undo button")
    # 5: Ctrl+Shift+Z with the focus on the 3D view
    page.mouse.click(150, 700)
    page.keyboard.press("Control+Shift+z")
    expect(1, "Ctrl+Shift+Z in the 3D view")
    # 6: a new edit drops the redo
    edit("typed left elbow", lambda: _type(page, "left_elbow", "20"))
    assert s.history()[1] == []
    # 7: typing without Enter, then Ctrl+Z in that box: the whole typed value goes, one step
    edit("typed right elbow, no Enter", lambda: _type(page, "right_elbow", "-25", enter=False))
    page.keyboard.press("Control+z")
    expect(2, "Ctrl+Z after typing")
    # 8: the Redo button
    click(page, "Redo")
    expect(3, "the Redo button")
    # 9: a keyframe edit by button
    edit("insert a keyframe", lambda: click(page, "Insert after"))
    assert s.history()[0][-1] == "insert after #0"
    # 10: the history list: back to point 1 (after the first typed value), then Ctrl+Y forward
    page.get_by_role("button", name=re.compile(r"^1\. left knee")).click()
    expect(1, "the history list")
    page.keyboard.press("Control+y")
    expect(2, "Ctrl+Y")
    shot(page, "studio-history.png")
    with page.expect_download() as download:
        click(page, "Save")
    assert open(download.value.path(), "rb").read() == states[2]  # what is saved is what is shown


def _camera(studio):
    (client,) = studio.server.get_clients().values()
    return np.asarray(client.camera.position), np.asarray(client.camera.look_at)


def test_camera_presets_change_the_view_and_the_camera_survives_a_reload(page, studio):
    page.mouse.click(150, 700)
    for name in ("Side", "Front"):
        position, look = preset_pose(name, studio.robot_view.position(0), studio.view.camera.height)
        click(page, name)
        wait_until(
            lambda p=position: np.allclose(_camera(studio)[0], p, atol=2e-3),
            timeout_s=30,
            what=f"the browser's camera on the {name} preset",
        )
        time.sleep(0.5)
        shot(page, f"studio-camera-{name.lower()}.png")
    side = np.asarray(Image.open(ARTIFACTS / "studio-camera-side.png").convert("RGB"), float)
    front = np.asarray(Image.open(ARTIFACTS / "studio-camera-front.png").convert("RGB"), float)
    assert (np.abs(side - front).sum(axis=2) > 60).mean() > 0.01  # the view changed
    page.reload()
    page.get_by_text("Keyframes").first.wait_for()
    wait_until(
        lambda: (
            len(studio.server.get_clients()) == 1
            and np.allclose(_camera(studio)[0], position, atol=2e-3)
        ),
        timeout_s=60,
        what="the reloaded page's camera where it was (Front)",
    )
    assert (studio.data_dir / "studio" / "camera.json").exists()


def _orange(img: np.ndarray) -> np.ndarray:
    """The pixels of the ghost's orange hue (15°…55°, saturated), alone or blended over the navy
    robot and shaded (the navy robot is at 216°, the green support foot at 140°)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    hi, lo = img.max(axis=-1), img.min(axis=-1)
    hue = np.degrees(np.arctan2(np.sqrt(3) * (g - b), 2 * r - g - b)) % 360
    return (hue > 15) & (hue < 55) & (hi - lo > 0.3 * hi) & (hi > 20)


def _scene(name: str) -> np.ndarray:
    """A saved screenshot's 3D view (RGB, the sidebar cut off)."""
    return np.asarray(Image.open(ARTIFACTS / name).convert("RGB"), float)[:, :SCENE_WIDTH_PX]


def test_the_ghost_is_orange_over_the_robot_and_new_clears_it(page, studio):
    s = studio.session
    dyn = studio.sidebar[DynamicsPanel]
    earlier = dyn.preview.result
    click(page, "Simulate")
    # this click's result (an earlier test's "simulated in" may still be on the page)
    wait_until(lambda: dyn.preview.result is not earlier and not dyn.preview.busy, timeout_s=120,
               what="the simulation's result")  # fmt: skip
    # the page shows it (the legend's "simulated in MuJoCo" is not it)
    wall_s = dyn.preview.result.wall_s
    page.get_by_text(f"simulated in {wall_s:.2f} s").first.wait_for(timeout=120_000)
    click(page, "Side")
    studio.wait_drawn()
    shot(page, "studio-ghost.png")
    page.get_by_text("Show ghost", exact=True).click()
    wait_until(lambda: not dyn.show_ghost.value, what="Show ghost off")
    studio.wait_drawn()
    shot(page, "studio-no-ghost.png")
    ghost, bare = _scene("studio-ghost.png"), _scene("studio-no-ghost.png")
    differs = np.abs(ghost - bare).sum(axis=2) > 60  # where the ghost is drawn
    assert differs.sum() > 500, differs.sum()
    assert _orange(ghost[differs]).mean() > 0.7  # there it is orange, over robot and floor alike
    assert _orange(bare[differs]).mean() < 0.1
    page.get_by_text("Show ghost", exact=True).click()
    wait_until(lambda: dyn.show_ghost.value, what="Show ghost on")
    before = s.motion
    click(page, "New")  # a new document: the old simulation's ghost goes
    wait_until(lambda: s.motion is not before and not dyn._ghost_root.visible, what="the clear")
    studio.wait_drawn()
    shot(page, "studio-new-cleared.png")
    cleared = _scene("studio-new-cleared.png")
    assert _orange(cleared).sum() < 0.3 * _orange(ghost).sum()
    click(page, "Undo")
    wait_until(lambda: s.motion is before, what="undo of New")


def test_a_refused_file_shows_only_the_red_notice(page, studio):
    page.locator("input[type=file]").set_input_files(
        files=[{"name": "nan.json", "mimeType": "application/json", "buffer": b"[NaN]"}]
    )
    page.get_by_text("Not done").first.wait_for(timeout=30_000)
    shot(page, "studio-refused-file.png")
    assert page.get_by_text("File uploaded successfully.").filter(visible=True).count() == 0
    page.locator("input[type=file]").set_input_files(
        files=[
            {
                "name": "ok.json",
                "mimeType": "application/json",
                "buffer": studio.session.save_bytes(),
            }
        ]
    )
    page.get_by_text("Opened").first.wait_for(timeout=30_000)
