"""The animator's workspace in a real Chromium at 1280×800 (issue #15): the layout shows the work
without scrolling, the timeline's keyframe handles retime by a real mouse drag (one undo step), a
click on a handle or on a keyframe's line in the strip selects it, and the playhead scrubs.
Screenshots go to test-artifacts/.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from studio.app import page_title, start_studio
from studio.browser_hooks import KEY_CLICK_LABEL
from studio.panels.keyframes import key_labels
from studio.panels.playback import PlaybackPanel
from studio.panels.timeline import TimelinePanel
from studio.sidebar import TABS
from tests.studio.test_browser import (
    ARTIFACTS,
    CHROMIUM,
    LIGHTING,
    chromium_context,
    click,
    open_page,
    playhead,
    playhead_s,
    slider_input,
    wait_until,
)

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]

VIEW = {"width": 1280, "height": 800}
# the main action of each tab, and what is always in view (selection, undo, the timeline)
TAB_ACTIONS = {
    "Pose": ("L → R", "Home"),
    "Dynamics": ("Simulate",),
    "Enhance & jobs": ("Launch job",),
    "Export": ("Download export",),
    "Library": ("Open motion", "New motion"),
}
ALWAYS = ("Undo", "Insert after", "Play")


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    st = start_studio(
        port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"), lighting=LIGHTING
    )
    yield st
    st.stop()


@pytest.fixture(scope="module")
def page(tmp_path_factory, studio):
    for ctx in chromium_context(tmp_path_factory):
        thumb = lambda p: p.locator(".multi-slider-thumb").first  # noqa: E731
        yield open_page(ctx, studio, thumb, lambda p: slider_input(p, "left_knee"), viewport=VIEW)


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    time.sleep(0.5)  # let the browser render the last frame
    page.screenshot(path=str(ARTIFACTS / name))
    assert (ARTIFACTS / name).stat().st_size > 10_000


def in_view(box) -> bool:
    return (
        box is not None
        and box["x"] >= 0
        and box["y"] >= 0
        and box["x"] + box["width"] <= VIEW["width"]
        and box["y"] + box["height"] <= VIEW["height"]
    )


def test_every_tabs_actions_are_in_view_at_1280x800(page, studio):
    title = page_title(studio.session.motion.name)
    wait_until(lambda: page.title() == title, what=f"the page title {title!r}")
    assert page.get_by_text(title).first.is_visible()  # the main panel's title bar
    for tab, actions in TAB_ACTIONS.items():
        page.get_by_role("tab", name=tab, exact=True).click()
        for name in actions + ALWAYS:
            button = page.get_by_role("button", name=name, exact=True)
            button.wait_for(state="visible", timeout=10_000)
            assert in_view(button.bounding_box()), f"{tab}: {name} at {button.bounding_box()}"
        for what in (page.locator(".multi-slider").first, playhead(page)):
            assert in_view(what.bounding_box()), f"{tab}: the timeline"
        scroll = page.evaluate("[document.scrollingElement.scrollHeight, window.innerHeight]")
        assert scroll[0] <= scroll[1], f"{tab}: the page scrolls ({scroll})"
    assert set(TAB_ACTIONS) == set(TABS)
    page.get_by_role("tab", name="Pose", exact=True).click()
    shot(page, "studio-workspace.png")


def _thumb_centre(page, k: int) -> tuple[float, float]:
    box = page.locator(".multi-slider-thumb").nth(k).bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def _drag(page, start: tuple[float, float], dx: float, steps: int = 12) -> None:
    page.mouse.move(*start)
    page.mouse.down()
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        page.mouse.move(start[0] + s * dx, start[1])
        time.sleep(0.03)
    page.mouse.up()


def test_dragging_a_keyframe_handle_retimes_it_and_one_undo_restores(page, studio):
    s, timeline = studio.session, studio.sidebar[TimelinePanel]
    before, k = s.motion, 4
    track = page.locator(".multi-slider-track-container").first.bounding_box()
    svg = page.locator(".gs-timeline svg").first.bounding_box()
    assert abs(svg["x"] - track["x"]) < 3 and abs(svg["width"] - track["width"]) < 3  # aligned
    px_per_s = track["width"] / timeline.end
    _drag(page, _thumb_centre(page, k), 0.3 * px_per_s)  # 0.3 s later, in 12 mouse moves
    wait_until(lambda: s.motion.times[k] > before.times[k] + 0.2, what="the retime")
    wait_until(lambda: s.selected == k, what="the dragged keyframe selected")
    shot(page, "studio-timeline-drag.png")
    m = s.motion
    dt = m.times[k] - before.times[k]
    assert dt == pytest.approx(0.3, abs=0.03)
    assert m.tau[k - 1] == pytest.approx(before.tau[k - 1] + dt)  # the neighbouring τ change
    assert m.tau[k] == pytest.approx(before.tau[k] - dt)
    others = [i for i in range(m.n_phases) if i not in (k - 1, k)]
    np.testing.assert_array_equal(m.tau[others], before.tau[others])
    assert m.duration == pytest.approx(before.duration)
    np.testing.assert_array_equal(m.theta, before.theta)
    click(page, "Undo")  # the whole drag is one undo step
    wait_until(lambda: s.motion is before, what="one undo to restore the timing")
    wait_until(
        lambda: abs(_thumb_centre(page, k)[0] - track["x"] - before.times[k] * px_per_s) < 3,
        what="the handle back at its time",
    )


def test_clicking_a_keyframe_handle_or_its_line_selects_it(page, studio):
    s, timeline = studio.session, studio.sidebar[TimelinePanel]
    before = s.motion
    label = page.locator("label", has_text=re.compile("^Keyframe$")).get_attribute("for")
    keyframe_box = page.locator(f'[id="{label}"]')  # the Keyframes panel's selected keyframe
    thumbs = page.locator(".multi-slider").first.locator(".multi-slider-thumb")
    for k, how in ((2, "handle"), (6, "line"), (2, "line")):
        if how == "handle":  # press and release without moving: viser itself sends nothing
            page.mouse.click(*_thumb_centre(page, k))
        else:  # the strip's keyframe line, 5 px beside it (in its clickable zone)
            svg = page.locator(".gs-timeline svg").first.bounding_box()
            x = svg["x"] + svg["width"] * s.motion.times[k] / timeline.end + 5
            page.mouse.click(x, svg["y"] + 10)  # on the support lane
        wait_until(lambda k=k: s.selected == k, what=f"keyframe {k} selected by its {how}")
        wait_until(
            lambda k=k: keyframe_box.input_value() == key_labels(s.motion)[k],
            what=f"the Keyframe list showing #{k}",
        )
        ring = thumbs.nth(k).evaluate("e => getComputedStyle(e).boxShadow")
        assert "rgb(17, 17, 17)" in ring, ring  # the selected handle is ringed
        assert thumbs.nth(k - 1).evaluate("e => getComputedStyle(e).boxShadow") == "none"
        if k == 6:
            shot(page, "studio-timeline-click.png")
    assert s.motion is before  # a click retimes nothing
    assert not page.get_by_text(KEY_CLICK_LABEL).is_visible()  # the hook's box stays hidden


def test_dragging_the_playhead_scrubs(page, studio):
    playback = studio.sidebar[PlaybackPanel]
    slider = playhead(page)  # under the keyframe handles, on the same track
    track = slider.locator(".multi-slider-track-container").bounding_box()
    keys = page.locator(".multi-slider-track-container").first.bounding_box()
    assert abs(track["x"] - keys["x"]) < 1 and abs(track["width"] - keys["width"]) < 1
    px_per_s = track["width"] / playback.time.max
    t0 = float(studio.session.motion.times[studio.session.selected])
    wait_until(  # at rest, the playhead is at the selected keyframe's time
        lambda: abs(playhead_s(page, studio) - t0) < 0.01, what="the playhead at the key"
    )
    start = slider.locator(".multi-slider-thumb").bounding_box()
    before = studio.robot_view.position(0).copy()
    _drag(page, (start["x"] + start["width"] / 2, start["y"] + start["height"] / 2), px_per_s)
    wait_until(lambda: (studio.playback.time_s() or 0) > t0 + 0.8, what="the playhead scrubbed")
    assert not studio.playback.playing
    assert studio.playback.time_s() == pytest.approx(t0 + 1.0, abs=0.1)
    studio.wait_drawn()
    wait_until(
        lambda: np.linalg.norm(studio.robot_view.position(0) - before) > 1e-4,
        what="the robot drawn at the playhead",
    )
    shot(page, "studio-timeline-scrub.png")
