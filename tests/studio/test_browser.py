"""End-to-end in a real Chromium (Debian's, driven by playwright) against an in-process studio.

Everything is done in the browser: clicks, slider input, hotkeys, downloads, uploads, two tabs,
and a real mouse drag of the left foot's gizmo arrow (its screen position is projected from the
camera the browser reports to the server).
"""

from __future__ import annotations

import re
import time
import weakref
from pathlib import Path

import numpy as np
import pytest
import viser

from engine.robot import load_robot
from studio.app import start_studio
from studio.panels.joints import display_signs, joint_label, limb_of
from studio.sidebar import TABS

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--headless",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
M = np.diag([1.0, -1.0, 1.0])
_ROBOT = load_robot("khr1-21")
SHOWN_SIGN = dict(zip(_ROBOT.joints.names, display_signs(_ROBOT).tolist(), strict=True))
LOAD_MS = 180_000  # [ms] the first render alone can take ~35 s on a loaded machine
# The 3D view's render resolution in the tests (viser's ``fixedDpr`` page parameter): Chromium
# renders WebGL in software here, and half the resolution (a quarter of the pixels) makes the
# browser tests ~3× faster on 2 cores. Only the canvas is affected: the page's layout (CSS
# pixels), its text and the bounding-box checks are the same.
RENDER_DPR = 0.5
# The other browser files' studios light the scene "plain" (studio/scene.configure_lighting): in
# software WebGL the default environment map costs ≈ 16 CPU-seconds per page load, half the page's
# load. This file keeps the default lighting, so the studio as shipped is tested in a real browser.
LIGHTING = "plain"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]


@pytest.fixture(scope="module")
def studio(tmp_path_factory):

    st = start_studio(port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"))
    yield st
    st.stop()


def chromium_context(tmp_path_factory, height: int = 1000):
    """Yield a fresh headless Chromium (Debian's) context with downloads enabled."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": height},
            accept_downloads=True,
        )
        yield ctx
        ctx.close()


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory)


def page_url(url: str) -> str:
    """The studio's ``url`` (token included) with the tests' 3D render resolution."""
    return f"{url}{'&' if '?' in url else '?'}fixedDpr={RENDER_DPR}"


def open_page(context, studio, *ready, viewport: dict | None = None):
    """A new page of ``context`` on ``studio`` (render resolution RENDER_DPR; ``viewport`` size
    if given), loaded: the Undo button (always shown) and every locator ``ready(page)`` gives are
    there. Waits and clicks without a timeout of their own get LOAD_MS (software WebGL on a
    loaded machine)."""
    page = context.new_page()
    if viewport is not None:
        page.set_viewport_size(viewport)
    page.set_default_timeout(LOAD_MS)
    page.goto(page_url(studio.url), timeout=LOAD_MS)
    page.get_by_role("button", name="Undo", exact=True).wait_for(timeout=LOAD_MS)
    for locator in ready:
        locator(page).wait_for(timeout=LOAD_MS)
    return page


def _open(context, studio):
    return open_page(
        context,
        studio,
        lambda pg: pg.get_by_text("Keyframes").first,
        lambda pg: slider_input(pg, "left_knee"),
    )


@pytest.fixture(scope="module")
def page(context, studio):
    return _open(context, studio)


def wait_until(predicate, timeout_s: float = 10.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def reveal(page, locator) -> None:
    """Make ``locator`` visible: if it is not, show each tab of the main panel until it is.

    A tab just clicked renders its content a moment later (seconds on a loaded machine), so
    each tab is given a moment, and a second round a longer one, before the next is tried.
    """
    if locator.is_visible():
        return
    for wait_ms in (300, 5_000):
        for tab in TABS:
            page.get_by_role("tab", name=tab, exact=True).click()
            if _shows(locator, timeout_ms=wait_ms):
                return


def slider_input(page, label: str):
    """The number box beside the slider labelled ``label`` (a joint name: its label in words)."""
    label = joint_label(label) if label in SHOWN_SIGN else label
    lab = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$"))
    slider_id = lab.get_attribute("for")
    row = page.locator(f'[id="{slider_id}"]').locator("xpath=..")
    return row.locator("input:not([type=hidden])")


def shown_angle(name: str, model_deg: float) -> float:
    """Joint ``name``'s angle [deg] as the Pose panel shows it (right side mirrored)."""
    return SHOWN_SIGN[name] * model_deg


FILL_TRIES, FILL_MS = 3, 40_000  # a box hidden for 20 s or deaf for 40 s is found again
OPENED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # page → limb folders opened


def set_slider(page, label: str, value: float) -> None:
    """Type ``value`` into a slider's box; a joint's ``value`` is in the model's convention.

    A limb folder is opened by a click only if it starts collapsed (arms, head: the studio
    expands the legs) and this helper has not opened it on this page yet: deciding by whether
    the box showed within a moment closed open folders on loaded machines (two tabs, 2 cores),
    where the box then stayed hidden. The box is looked up again, up to FILL_TRIES times.
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout  # noqa: PLC0415 - optional

    shown = shown_angle(label, value) if label in SHOWN_SIGN else value
    for attempt in range(FILL_TRIES):
        box = slider_input(page, label)
        if label in SHOWN_SIGN:
            limb = limb_of(label)
            folder = page.get_by_text(limb, exact=True).first
            reveal(page, folder)
            opened = OPENED.setdefault(page, set())
            if not limb.endswith("leg") and limb not in opened:
                if not _shows(box, timeout_ms=2_000):  # collapsed (else a test opened it)
                    folder.click()
                opened.add(limb)
        try:
            box.wait_for(state="visible", timeout=20_000)
            box.fill(f"{shown:g}", timeout=FILL_MS)
        except PlaywrightTimeout:
            if attempt == FILL_TRIES - 1:
                raise
            page.bring_to_front()
            continue
        box.press("Enter")
        return


def _shows(locator, timeout_ms: float) -> bool:
    """Whether ``locator`` is visible within ``timeout_ms`` (a tab just clicked renders its
    content a moment later: an open folder must not be taken for a collapsed one)."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout  # noqa: PLC0415 - optional

    try:
        locator.wait_for(state="visible", timeout=timeout_ms)
    except PlaywrightTimeout:
        return False
    return True


def playhead(page):
    """The timeline's playhead handle (a one-handle multi-slider labelled "Playhead (s)")."""
    label = page.locator("label").filter(has_text=re.compile(r"^Playhead \(s\)$"))
    return page.locator(f'[id="{label.get_attribute("for")}"]')


def playhead_s(page, studio) -> float:
    """Where the browser draws the playhead [s] (its handle's offset along the track)."""
    left = playhead(page).locator(".multi-slider-thumb").evaluate("e => e.style.left")
    return float(left.rstrip("%")) / 100 * float(studio.playback.time.max)


def click(page, name: str) -> None:
    button = page.get_by_role("button", name=name, exact=True)
    reveal(page, button)
    button.click()


def select_keyframe(page, k: int) -> None:
    page.locator("label", has_text=re.compile("^Keyframe$")).click()
    page.get_by_role("option", name=re.compile(rf"^#{k} ")).click()


def joint(studio, name: str, k: int | None = None) -> float:
    s = studio.session
    return float(s.motion.theta[s.selected if k is None else k, s.robot.joints.index(name)])


def test_page_loads_with_the_demo_step(page, studio):
    assert page.get_by_text("forward step 3 cm").first.is_visible()
    assert page.get_by_text("#0  t=0.00 s  start").count() >= 1
    assert studio.session.motion.n_phases == 8


def test_add_keyframe(page, studio):
    select_keyframe(page, 2)
    wait_until(lambda: studio.session.selected == 2, what="selection of keyframe 2")
    n = studio.session.motion.n_phases
    click(page, "Insert after")
    wait_until(lambda: studio.session.motion.n_phases == n + 1, what="a new keyframe")
    assert studio.session.selected == 3
    click(page, "Delete")  # back to the demo's 9 keyframes for the steps below
    wait_until(lambda: studio.session.motion.n_phases == n, what="the deletion")


def test_slider_changes_the_servers_motion(page, studio):
    select_keyframe(page, 1)
    wait_until(lambda: studio.session.selected == 1, what="selection of keyframe 1")
    before = studio.session.motion
    set_slider(page, "right_shoulder_roll", 40)
    wait_until(lambda: abs(np.degrees(joint(studio, "right_shoulder_roll")) - 40) < 1e-9)
    changed = np.flatnonzero(np.any(studio.session.motion.theta != before.theta, axis=1))
    assert changed.tolist() == [1]


def _screen_point(page, studio, p_world: np.ndarray) -> tuple[float, float]:
    """Where the world point p_world (3,) [m] appears on the page (CSS pixels).

    The camera is the one the browser reported (viser's OpenCV convention: x right, y down,
    z forward; ``fov`` vertical), projected onto the canvas's box.
    """

    (client,) = studio.server.get_clients().values()
    cam = client.camera
    R_world_cam = viser.transforms.SO3(np.asarray(cam.wxyz)).as_matrix()
    p_cam = R_world_cam.T @ (np.asarray(p_world) - np.asarray(cam.position))
    box = page.locator("canvas").first.bounding_box()
    f = (box["height"] / 2) / np.tan(cam.fov / 2)
    return (
        box["x"] + box["width"] / 2 + f * p_cam[0] / p_cam[2],
        box["y"] + box["height"] / 2 + f * p_cam[1] / p_cam[2],
    )


def _drag_gizmo_axis(page, studio, name: str, axis: int, distance_m: float) -> None:
    """Drag gizmo ``name``'s arrow ``axis`` (0 = x) by ``distance_m`` with the real mouse."""
    g = studio.gizmos.handles[name]

    R = viser.transforms.SO3(np.asarray(g.wxyz)).as_matrix()
    a = R[:, axis]
    grab = np.asarray(g.position) + 0.75 * studio.gizmos.scale * a  # on the arrow's shaft
    u0, v0 = _screen_point(page, studio, grab)
    u1, v1 = _screen_point(page, studio, grab + distance_m * a)
    page.mouse.move(u0, v0)
    page.mouse.down()
    for s in np.linspace(0.0, 1.0, 11)[1:]:
        page.mouse.move(u0 + s * (u1 - u0), v0 + s * (v1 - v0))
        time.sleep(0.03)
    page.mouse.up()


def test_left_foot_gizmo_drag_then_undo(page, studio):
    s = studio.session
    select_keyframe(page, 2)  # phase 2 of the step: the right foot supports, the left swings
    wait_until(lambda: s.selected == 2, what="selection of keyframe 2")
    assert s.motion.support[1] == "right_foot"
    studio.wait_drawn()
    before = s.motion
    T_left, T_right = s.segment_pose("left_foot"), s.segment_pose("right_foot")
    target = T_left[:3, 3] + np.array([0.02, 0.0, 0.0])
    gizmo = studio.gizmos.handles["left_foot"]
    steps = len(s.history()[0])
    drags = 0
    for _ in range(3):  # a real mouse drag lands within a pixel; correct the rest by re-dragging
        remaining = float(target[0] - np.asarray(gizmo.position)[0])
        if abs(remaining) < 3e-4:
            break
        version = s.version
        _drag_gizmo_axis(page, studio, "left_foot", 0, remaining)
        drags += 1
        wait_until(lambda v=version: s.version > v, what="the drag to reach the server")
        wait_until(lambda: studio.gizmos.dragging is None, what="the end of the drag")
    np.testing.assert_allclose(np.asarray(gizmo.position), target, atol=1e-3)
    np.testing.assert_allclose(s.segment_pose("left_foot")[:3, 3], target, atol=1e-3)
    np.testing.assert_allclose(s.segment_pose("right_foot")[:3, 3], T_right[:3, 3], atol=1e-3)
    knee = np.degrees(joint(studio, "left_knee"))
    assert abs(knee - np.degrees(before.theta[2, s.robot.joints.index("left_knee")])) > 0.1
    wait_until(  # the slider shows 0.1°
        lambda: abs(float(slider_input(page, "left_knee").input_value()) - knee) < 0.051,
        what="the browser's left_knee slider to follow the IK",
    )
    # Each drag (the first and any correction) is exactly one undo step, however long it took
    assert len(s.history()[0]) == steps + drags, s.history()
    for _ in range(drags):
        version = s.version
        click(page, "Undo")
        wait_until(lambda v=version: s.version > v, timeout_s=60, what="undo")
    wait_until(lambda: s.motion is before, timeout_s=60, what="undo")
    np.testing.assert_array_equal(s.motion.theta, before.theta)
    np.testing.assert_array_equal(s.segment_pose("left_foot"), T_left)


def test_undo_and_redo_hotkeys(page, studio):
    s = studio.session
    before = s.motion
    set_slider(page, "left_elbow", 30)
    wait_until(lambda: s.motion is not before, what="the slider edit")
    after = s.motion
    s.end_gesture()
    page.mouse.click(150, 700)  # leave the number box: focus the 3D view
    page.keyboard.press("Control+z")
    wait_until(lambda: s.motion is before, what="Ctrl+Z")
    page.keyboard.press("Control+Shift+z")
    wait_until(lambda: s.motion is after, what="Ctrl+Shift+Z")


def test_mirror_left_to_right_gives_the_symmetric_pose(page, studio):
    s = studio.session
    select_keyframe(page, 3)
    wait_until(lambda: s.selected == 3, what="selection of keyframe 3")
    set_slider(page, "left_shoulder_roll", 25)
    wait_until(lambda: abs(np.degrees(joint(studio, "left_shoulder_roll")) - 25) < 1e-9)
    assert joint(studio, "head_yaw") == 0.0
    click(page, "L → R")
    wait_until(
        lambda: abs(np.degrees(joint(studio, "right_shoulder_roll")) - 25) < 1e-9, what="mirror"
    )
    Ts = s.robot.segment_poses(s.motion.theta[3])  # trunk frame: the mirror plane is y = 0
    for i, name in enumerate(s.robot.segment_names):
        if name.startswith("left_"):
            r = s.robot.segment_index("right_" + name[5:])
            np.testing.assert_allclose(Ts[r, :3, 3], M @ Ts[i, :3, 3], atol=1e-12)
            np.testing.assert_allclose(Ts[r, :3, :3], M @ Ts[i, :3, :3] @ M, atol=1e-12)


def test_save_and_reopen_round_trip(page, studio, tmp_path):
    s = studio.session
    with page.expect_download() as download:
        click(page, "Save")
    saved = Path(download.value.path()).read_bytes()
    assert saved == s.save_bytes()
    saved_motion = s.motion
    set_slider(page, "right_knee", 60)
    wait_until(lambda: s.motion is not saved_motion, what="an edit after saving")
    path = tmp_path / "reopen.json"
    path.write_bytes(saved)
    page.locator("input[type=file]").set_input_files(str(path))
    wait_until(lambda: s.save_bytes() == saved, what="the re-opened document")
    np.testing.assert_allclose(s.motion.theta, saved_motion.theta, atol=1e-9)
    np.testing.assert_array_equal(s.motion.tau, saved_motion.tau)
    assert s.motion.support == saved_motion.support


def test_hostile_upload_shows_a_notice_and_keeps_the_document(page, studio):
    s = studio.session
    before, version = s.motion, s.version
    page.locator("input[type=file]").set_input_files(
        files=[{"name": "evil.json", "mimeType": "application/json", "buffer": b"{not json"}]
    )
    page.get_by_text(re.compile("evil.json: not (valid )?JSON")).first.wait_for(timeout=60_000)
    assert s.motion is before and s.version == version


def test_second_tab_sees_an_edit_made_in_the_first(page, context, studio):
    second = _open(context, studio)
    try:
        page.bring_to_front()  # the edit is made in the first tab, the one in front
        set_slider(page, "left_ankle_roll", 7.5)
        wait_until(lambda: abs(np.degrees(joint(studio, "left_ankle_roll")) - 7.5) < 1e-9)
        wait_until(
            lambda: abs(float(slider_input(second, "left_ankle_roll").input_value()) - 7.5) < 1e-6,
            what="the second tab's slider",
        )
    finally:
        second.close()


def test_play_moves_the_playhead_and_pause_stops_it(page, studio):
    click(page, "Play")
    wait_until(lambda: playhead_s(page, studio) > 0.2, what="the playhead to advance")
    assert studio.playback.playing
    click(page, "Pause")
    wait_until(lambda: not studio.playback.playing, what="pause")
    t = studio.playback.time_s()
    time.sleep(0.3)
    assert studio.playback.time_s() == t


def test_screenshot_of_the_editor(page, studio):
    select_keyframe(page, 2)  # back from the playhead to a keyframe with its gizmos
    wait_until(lambda: studio.session.selected == 2, what="selection of keyframe 2")
    studio.wait_drawn()
    time.sleep(0.5)  # let the browser render the last frame
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / "studio-editor.png"
    page.screenshot(path=str(path))
    assert path.stat().st_size > 10_000
