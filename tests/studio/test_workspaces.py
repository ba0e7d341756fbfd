"""Workspaces (studio/workspaces.py) without a browser: two library motions open in two
workspaces of one studio, each edited through its own Session; the edits stay apart, each
autosaves to its own file, the bound holds, a second open gives the first's URL, a motion edited
in one workspace cannot be opened, saved over or deleted in another, the new servers check the
same token and their own origin only, idle workspaces stop (edits saved back) and the main
studio's stop stops them all."""

from __future__ import annotations

import time
import urllib.error
import urllib.request
from urllib.parse import urlsplit

import pytest

from engine.errors import LibraryError
from engine.gaits.step import forward_step
from engine.program import MotionDocument
from studio import documents
from studio.app import autosave_file, page_title, start_studio
from studio.workspaces import MAX_WORKSPACES, WorkspaceError
from tests.studio.test_security import handshake


def _port(url: str) -> int:
    return urlsplit(url).port


def _guarded_like_the_main(main, url: str, token: str) -> None:
    """A workspace's server: the same token, its own origin only (not the main studio's)."""
    port = _port(url)
    ws = f"ws://127.0.0.1:{port}/?token={token}"
    assert handshake(ws, origin=f"http://127.0.0.1:{port}") == 101
    assert handshake(ws, origin=f"http://127.0.0.1:{_port(main.url)}") == 403
    assert handshake(f"ws://127.0.0.1:{port}/") == 403
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10)
    assert e.value.code == 403


def test_two_workspaces_edit_two_library_motions_apart(tmp_path):
    data = tmp_path / "data"
    main = start_studio(port=0, demo=True, data_dir=data)
    try:
        robot, registry = main.robot, main.workspaces
        lib = registry.library
        lib.save("a", MotionDocument(documents.new_motion(robot)), robot)
        lib.save("b", MotionDocument(forward_step(robot, 0.02, "right")), robot)
        for name in ("c", "d"):
            lib.save(name, MotionDocument(documents.new_motion(robot)), robot)
        assert main.library_commands.entries()  # the main studio sees the shared library

        url_a, started_a = main.library_commands.open_in_new_tab("a")
        url_b, started_b = registry.open("b")
        assert started_a and started_b
        token = main.server.gaitstudio_guard.access.token
        ports = {_port(main.url), _port(url_a), _port(url_b)}
        assert len(ports) == 3 and all(u.endswith(f"?token={token}") for u in (url_a, url_b))
        wa, wb = registry.studios()[1:]
        assert (wa.url, wb.url) == (url_a, url_b)
        assert registry.open("a") == (url_a, False)  # already open: its URL, no second copy
        assert page_title(wa.session.motion.name) == "gaitstudio — a"
        assert wa.library_commands.current == "a" and wb.library_commands.current == "b"

        # edits through each workspace's own Session stay in that workspace
        main_theta = main.session.motion.theta.copy()
        j = robot.joints.index("left_knee")
        wa.session.set_joint("left_knee", -0.5)
        wb.session.select(1)
        wb.session.set_joint("left_knee", -0.25)
        assert wa.session.motion.theta[0, j] == pytest.approx(-0.5)
        assert wb.session.motion.theta[1, j] == pytest.approx(-0.25)
        assert wb.session.motion.theta[0, j] != pytest.approx(-0.5)
        assert (main.session.motion.theta == main_theta).all()
        assert wa.wait_drawn() and wb.wait_drawn()

        # each autosaves to its own file; the main studio's stays where it was
        wa.session.flush_autosave()
        wb.session.flush_autosave()
        paths = {wa.session._autosave.path, wb.session._autosave.path}
        assert len(paths) == 2 and autosave_file(data, robot.name) not in paths
        for w, k, value in ((wa, 0, -0.5), (wb, 1, -0.25)):
            saved = documents.read(w.session._autosave.path, robot)
            assert saved.drawn.theta[k, j] == pytest.approx(value)

        # one editor per library motion: refused elsewhere, naming the editing tab
        with pytest.raises(LibraryError, match=url_a.replace("?", r"\?")):
            main.library_commands.open("a")
        with pytest.raises(LibraryError, match="another tab"):
            wb.library_commands.save_as("a")
        with pytest.raises(LibraryError, match="another tab"):
            main.library_commands.delete("b")
        wb.library_commands.save_as("b")  # a workspace's Save to library saves its own motion
        assert lib.open("b").drawn.theta[1, j] == pytest.approx(-0.25)
        assert lib.open("a").drawn.theta[0, j] != pytest.approx(-0.5)

        _guarded_like_the_main(main, url_a, token)

        # the bound (the main studio counts)
        registry.open("c")
        assert len(registry.studios()) == MAX_WORKSPACES == 4
        with pytest.raises(WorkspaceError, match="4"):
            registry.open("d")

        # idle workspaces stop, their edits saved back to the library
        stopped = registry.reap_idle(now=time.monotonic() + registry.idle_stop_s + 1.0)
        assert stopped and wa in stopped and registry.studios()[0] is main
        assert lib.open("a").drawn.theta[0, j] == pytest.approx(-0.5)
        main.library_commands.open("a")  # no longer edited elsewhere
        url_d, _ = registry.open("d")
        wd = registry.editor_of("d")
        wd.library_commands.new("e")  # it moved on: "d" may open again, autosaving elsewhere
        url_d2, started = registry.open("d")
        assert started and url_d2 != url_d
        assert registry.editor_of("d").autosave_path != wd.autosave_path
    finally:
        main.stop()
    assert registry.studios() == [main]  # the main studio's stop stopped every workspace
    with pytest.raises(WorkspaceError, match="stopping"):
        registry.open("c")
    with pytest.raises(OSError):
        urllib.request.urlopen(url_d, timeout=5)
