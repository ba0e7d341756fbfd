"""The motion library and *New from generator* end-to-end in a real Chromium (issue #15's
must-show): new, generate a 4-step walk, save it, duplicate, rename, delete (and restore), open
another and back; then simulate the walk in the browser: it stands (the board set and *Open in new
tab*: test_browser_library_set.py, a file of its own so the suite's two workers share the flows).
Screenshots in test-artifacts/. Waits are generous: the machine may be loaded."""

from __future__ import annotations

import re

import pytest

from studio.app import start_studio
from studio.panels.dynamics import DynamicsPanel
from studio.panels.library import LibraryPanel
from tests.studio.test_browser import (
    CHROMIUM,
    LIGHTING,
    LOAD_MS,
    chromium_context,
    click,
    open_page,
    wait_until,
)
from tests.studio.test_browser_jobs import fill, shot, status_text

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    st = start_studio(
        port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"), lighting=LIGHTING
    )
    yield st
    st.stop()


@pytest.fixture(scope="module")
def page(tmp_path_factory, studio):
    for context in chromium_context(tmp_path_factory, height=1400):
        yield open_page(context, studio)


def choose(page, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown labelled ``label``."""
    page.locator("label", has_text=re.compile(f"^{re.escape(label)}$")).first.click()
    page.get_by_role("option", name=option, exact=True).click()


def test_library_new_duplicate_rename_delete_open_and_a_generated_walk_stands(page, studio):
    s, panel = studio.session, studio.sidebar[LibraryPanel]
    lib, commands = panel.commands.library, panel.commands
    probe = page.locator("label").filter(has_text=re.compile("^Motion name$")).first
    if not probe.is_visible():
        page.get_by_text("Library", exact=True).first.click()
    probe.wait_for(state="visible", timeout=LOAD_MS)

    # new: an empty library motion, opened
    fill(page, "Motion name", "first")
    wait_until(lambda: panel.name.value == "first", timeout_s=60, what="the typed name")
    click(page, "New motion")
    wait_until(lambda: commands.current == "first", timeout_s=60, what="the new motion")
    assert s.motion.n_phases == 1 and lib.names() == ["first"]

    # generate a 4-step walk (the form's defaults: walk, 4 steps, 3 cm) and save it as "walk"
    click(page, "Generate")
    wait_until(lambda: s.motion.n_phases == 21, timeout_s=120, what="the generated walk")
    walk = s.motion
    assert walk.meta["steps"] == 4 and walk.meta["length_m"] == pytest.approx(0.03)
    fill(page, "Motion name", "walk")
    wait_until(lambda: panel.name.value == "walk", timeout_s=60, what="the typed name")
    click(page, "Save to library")
    wait_until(lambda: lib.names() == ["first", "walk"], timeout_s=60, what="the saved walk")
    page.get_by_text("editing walk").first.wait_for()

    # duplicate, rename the copy, delete it (to the trash), restore it
    choose(page, "Library motion", "walk")
    fill(page, "Motion name", "walk copy")
    wait_until(lambda: panel.name.value == "walk copy", timeout_s=60, what="the typed name")
    click(page, "Duplicate motion")
    wait_until(lambda: "walk copy" in lib.names(), timeout_s=60, what="the duplicate")
    choose(page, "Library motion", "walk copy")
    fill(page, "Motion name", "walk B")
    wait_until(lambda: panel.name.value == "walk B", timeout_s=60, what="the typed name")
    click(page, "Rename motion")
    wait_until(lambda: lib.names() == ["first", "walk", "walk B"], timeout_s=60, what="rename")
    assert lib.open("walk B").drawn.theta.tolist() == walk.theta.tolist()
    choose(page, "Library motion", "walk B")
    click(page, "Delete motion")
    wait_until(lambda: lib.names() == ["first", "walk"], timeout_s=60, what="the deletion")
    assert [t.name for t in lib.trash()] == ["walk B"]
    page.get_by_text(re.compile("is in the trash")).first.wait_for()
    click(page, "Restore deleted")
    wait_until(lambda: "walk B" in lib.names(), timeout_s=60, what="the restore")
    shot(page, "studio-library.png")

    # open another motion, then the walk again
    choose(page, "Library motion", "first")
    click(page, "Open motion")
    wait_until(lambda: s.motion.n_phases == 1, timeout_s=60, what="'first' opened")
    choose(page, "Library motion", "walk")
    click(page, "Open motion")
    wait_until(lambda: s.motion.n_phases == 21, timeout_s=60, what="'walk' opened")
    assert s.motion.theta.tolist() == walk.theta.tolist() and commands.current == "walk"

    # simulate it in the browser: it stands
    dyn = studio.sidebar[DynamicsPanel]
    click(page, "Simulate")
    wait_until(lambda: dyn.preview.result is not None and not dyn.preview.busy, timeout_s=300,
               what="the simulation")  # fmt: skip
    r = dyn.preview.result
    assert r.motion.theta.tolist() == walk.theta.tolist()
    assert not r.fell, r.fall_reason
    page.get_by_text(re.compile("stood")).first.wait_for()
    assert "stood" in status_text(page)
    page.get_by_text(re.compile("stood")).first.scroll_into_view_if_needed()
    shot(page, "studio-walk-stands.png")
