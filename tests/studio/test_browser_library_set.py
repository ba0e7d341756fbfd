"""The library's board set and workspaces end-to-end in a real Chromium (issue #15): *Export set*
is refused without a slot, then slots are set on two motions and its .zip holds exactly what
`Library.export_set` writes; *Upload set to board* is off without `--board-port`. *Open in new
tab*: a library motion in a workspace of its own (studio/workspaces.py), opened from the link in a
second page, edited there without touching the main studio's document. The studio and page
fixtures are test_browser_library.py's (one studio per module). Screenshots in test-artifacts/.
Without a browser, tests/studio/test_workspaces.py (real servers and websockets) and
tests/studio/test_library_set.py (a real `serve --board-port` process against the pty board
emulator) cover the same features."""

from __future__ import annotations

import io
import re
import zipfile
from pathlib import Path

from engine import library_set
from engine.program import MotionDocument
from engine.robot import load_robot
from studio import documents
from studio.app import page_title
from studio.library_set import NO_PORT_HINT
from studio.panels.library import LibraryPanel
from tests.studio.test_browser import LOAD_MS, click, wait_until
from tests.studio.test_browser_jobs import shot
from tests.studio.test_browser_library import choose, page, pytestmark, studio

__all__ = ["page", "pytestmark", "studio"]  # the fixtures and marks this module uses


def test_export_set_downloads_what_the_cli_writes_and_upload_needs_a_board_port(
    page, studio, tmp_path
):
    s, panel = studio.session, studio.sidebar[LibraryPanel]
    lib, commands = panel.commands.library, panel.commands
    for name in lib.slots().values():
        commands.set_slot(name, None)
    commands.save_as("set A")
    s.set_joint("left_knee", -0.4)
    commands.save_as("set B")  # two motions that differ
    probe = page.locator("label").filter(has_text=re.compile("^Set format$")).first
    if not probe.is_visible():
        page.get_by_text("Library", exact=True).first.click()
    probe.wait_for(state="visible", timeout=LOAD_MS)

    click(page, "Export set")  # no slot yet: refused, nothing sent
    page.get_by_text(re.compile("no motion of the library has a board slot")).first.wait_for()
    upload = page.get_by_role("button", name="Upload set to board", exact=True)
    assert upload.is_disabled() and panel.upload_set.hint == NO_PORT_HINT

    for name, slot in (("set A", "3"), ("set B", "12")):
        choose(page, "Library motion", name)
        wait_until(lambda n=name: panel.motion.value == n, timeout_s=60, what="the motion")
        choose(page, "Board slot", slot)
        wait_until(lambda v=slot: panel.slot.value == v, timeout_s=60, what="the chosen slot")
        click(page, "Set slot")
        wait_until(lambda n=name, v=slot: lib.slots().get(int(v)) == n, timeout_s=60,
                   what=f"slot {slot} of {name!r}")  # fmt: skip
    choose(page, "Set format", "rcb1-upload")
    wait_until(lambda: panel.set_format.value == "rcb1-upload", timeout_s=60, what="the format")
    with page.expect_download(timeout=LOAD_MS) as download:
        click(page, "Export set")
    assert download.value.suggested_filename == "gaitstudio-set-rcb1-upload.zip"
    data = Path(download.value.path()).read_bytes()
    written = library_set.export_set(lib, "rcb1-upload", tmp_path, load_robot)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        got = {n: z.read(n) for n in z.namelist()}
    assert list(got) == ["03 set A.rcb1", "12 set B.rcb1"]
    assert got == {p.name: p.read_bytes() for p in written}
    assert got["03 set A.rcb1"] != got["12 set B.rcb1"]
    page.get_by_text(re.compile("2 file\\(s\\) of 2 motion\\(s\\)")).first.wait_for()
    shot(page, "studio-library-set.png")


def test_open_in_new_tab_edits_another_motion_in_a_studio_of_its_own(page, studio):
    s, commands, robot = studio.session, studio.library_commands, studio.robot
    for name in ("kick left", "kick right"):
        commands.library.save(name, MotionDocument(documents.new_motion(robot)), robot)
    commands.changed_elsewhere()  # saved behind the studio's back: the list redraws
    before, selected = s.document, s.selected
    page.get_by_role("tab", name="Library", exact=True).click()  # one click, not every tab
    choose(page, "Library motion", "kick right")
    click(page, "Open in new tab")
    link = page.get_by_role("link", name=re.compile("kick right"))
    link.wait_for(timeout=LOAD_MS)
    tab = studio.workspaces.editor_of("kick right")
    assert tab is not None and tab is not studio and link.get_attribute("href") == tab.url
    assert link.get_attribute("target") == "_blank"

    with page.context.expect_page(timeout=LOAD_MS) as opened:
        link.click()
    page2 = opened.value
    page2.set_default_timeout(LOAD_MS)
    page2.get_by_role("button", name="Undo", exact=True).wait_for(timeout=LOAD_MS)
    assert page2.url == tab.url
    wait_until(lambda: page2.title() == "gaitstudio — kick right", timeout_s=60, what="title")
    assert page.title() == page_title(s.motion.name) != page2.title()

    # an edit in the second page (a keyframe inserted) goes to the workspace's document only
    keys = len(tab.session.motion.theta)
    click(page2, "Insert after")
    wait_until(lambda: len(tab.session.motion.theta) == keys + 1, timeout_s=60,
               what="the keyframe inserted in the new tab")  # fmt: skip
    assert s.document is before and s.selected == selected
    assert len(commands.library.open("kick right").drawn.theta) == keys  # saved on Save/close
    shot(page2, "studio-new-tab.png")
    page2.close()
