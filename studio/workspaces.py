"""Workspaces: several complete studios in one `gaitstudio serve` process, so that browser tabs
may work on different motions.

A workspace is a whole studio (studio/app.py ``Studio``: its own ``Session``, scene, GUI, redraw
loop, preview service and autosave file) on its own viser server (its own free port, the same
access token and the same origin rules: studio/security.py), over the same data dir, job store
and motion library (one shared :class:`engine.library.Library`). The first workspace is the main
studio (``start_studio``); the Library panel's *Open in new tab* starts the others, each editing
one library motion.

Safety: a library motion is edited by at most one workspace at a time. Every workspace's library
commands take the registry's one lock, and opening, saving as, renaming or deleting a motion that
another workspace edits is refused with that workspace's URL; *Open in new tab* on it gives its
URL instead of a second copy. At most :data:`MAX_WORKSPACES` run at once (the main one included).
When the main studio stops, every workspace stops; a workspace no browser has been connected to
for :data:`IDLE_STOP_S` is stopped. A stopped workspace first saves its edits back to its library
motion and flushes its autosave.
"""

from __future__ import annotations

import hashlib
import html
import logging
import re
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from engine.errors import LibraryError, StudioError
from engine.library import Library
from engine.paths import data_dir as resolve_data_dir

if TYPE_CHECKING:
    from studio.session import Session

log = logging.getLogger(__name__)

MAX_WORKSPACES = 4  # studios in one process, the main one included
IDLE_STOP_S = 900.0  # a workspace without a connected browser for this long [s] is stopped
REAP_PERIOD_S = 30.0  # how often idle workspaces are looked for [s]


class WorkspaceError(StudioError):
    """A workspace cannot be opened (the bound is reached, the studio is stopping)."""


def workspace_autosave_file(data_dir: str | Path | None, robot_name: str, motion: str) -> Path:
    """Where the workspace editing library motion ``motion`` autosaves:
    <data dir>/autosave/<robot>.tab-<safe name>-<hash>.json (the main studio's is <robot>.json)."""
    safe = re.sub(r"[^A-Za-z0-9_-]+", "_", motion)[:40] or "motion"
    digest = hashlib.sha256(motion.encode()).hexdigest()[:8]
    return resolve_data_dir(data_dir) / "autosave" / f"{robot_name}.tab-{safe}-{digest}.json"


def tab_link_html(name: str, url: str) -> str:
    """A link that opens ``url`` (the workspace editing ``name``) in a new browser tab."""
    href, label = html.escape(url, quote=True), html.escape(name)
    return (
        f'<a href="{href}" target="_blank" rel="noopener" style="font-weight:600">'
        f"Open “{label}” in its tab ↗</a>"
    )


class Workspaces:
    """The studios of one process: ``main`` first, then those *Open in new tab* started.

    ``launch(name, registry)`` starts a studio editing library motion ``name`` (on a free port)
    and returns it running; a studio is anything with ``session``, ``url``, ``server``,
    ``library_commands`` and ``stop()``.
    """

    def __init__(
        self,
        launch: Callable[[str, Workspaces], Any],
        library: Library,
        limit: int = MAX_WORKSPACES,
        idle_stop_s: float = IDLE_STOP_S,
    ) -> None:
        self.library = library
        self.limit = limit
        self.idle_stop_s = idle_stop_s
        self.lock = threading.RLock()  # every workspace's library commands take it
        self._launch = launch
        self._studios: list[Any] = []
        self._last_seen: dict[int, float] = {}  # id(studio) → when a client was last connected
        self._stopping = threading.Event()
        self._reaper = threading.Thread(target=self._reap_loop, name="workspaces", daemon=True)

    @property
    def main(self) -> Any:
        """The main studio (the first one added)."""
        return self._studios[0] if self._studios else None

    def studios(self) -> list[Any]:
        """The running studios, the main one first."""
        with self.lock:
            return list(self._studios)

    def add(self, studio: Any) -> None:
        """Register a running studio (the first is the main one; it starts the idle reaper)."""
        with self.lock:
            self._studios.append(studio)
            self._last_seen[id(studio)] = time.monotonic()
            if len(self._studios) == 1:
                self._reaper.start()

    def editor_of(self, name: str, but: Session | None = None) -> Any:
        """The studio whose document is library motion ``name`` (not the one of ``but``)."""
        with self.lock:
            for st in self._studios:
                if st.session is not but and st.library_commands.current == name:
                    return st
        return None

    def check_free(self, name: str, session: Session) -> None:
        """LibraryError if a studio other than ``session``'s edits library motion ``name``."""
        other = self.editor_of(name, but=session)
        if other is not None:
            raise LibraryError(f"{name!r} is being edited in another tab: {other.url}")

    def open(self, name: str) -> tuple[str, bool]:
        """The URL of the studio editing library motion ``name`` and whether it was started now
        (a motion already open somewhere gives that studio's URL); WorkspaceError at the bound."""
        with self.lock:
            if self._stopping.is_set():
                raise WorkspaceError("the studio is stopping: no new tab")
            other = self.editor_of(name)
            if other is not None:
                return other.url, False
            self.library.open(name)  # LibraryError (no such motion) before a server starts
            if len(self._studios) >= self.limit:
                raise WorkspaceError(
                    f"{len(self._studios)} workspaces are open, the most one studio runs "
                    f"({self.limit}): close a tab (it stops after {self.idle_stop_s:.0f} s "
                    "without a browser) or open the motion in this tab"
                )
            studio = self._launch(name, self)
            self.add(studio)
        log.info("workspace for %r on %s", name, studio.url)
        return studio.url, True

    def autosave_path(self, path: Path) -> Path:
        """``path``, or ``path`` with -2, -3, … before its suffix while a running studio
        autosaves there (a motion reopened after its first workspace moved to another)."""
        with self.lock:
            used = {getattr(st, "autosave_path", None) for st in self._studios}
        candidate, n = path, 1
        while candidate in used:
            n += 1
            candidate = path.with_name(f"{path.stem}-{n}{path.suffix}")
        return candidate

    def library_changed(self, source: Any) -> None:
        """Tell every other studio's library commands that the library changed."""
        for st in self.studios():
            if st.library_commands is not source:
                st.library_commands.changed_elsewhere()

    def close(self, studio: Any) -> None:
        """Stop one workspace (not the main one): its edits go back to its library motion, its
        autosave is flushed, its server stops."""
        with self.lock:
            if studio not in self._studios or studio is self.main:
                return
            self._studios.remove(studio)
            self._last_seen.pop(id(studio), None)
        try:
            studio.library_commands.save_back()
        except StudioError as e:  # the autosave still holds the edit
            log.error("workspace %s: saving back failed: %s", studio.url, e)
        studio.session.flush_autosave()
        studio.stop()

    def stop_all(self) -> None:
        """Stop every workspace but the main one (the main studio stops itself)."""
        self._stopping.set()
        for st in self.studios()[1:]:
            self.close(st)

    def reap_idle(self, now: float | None = None) -> list[Any]:
        """Stop the workspaces no client has been connected to for ``idle_stop_s``; returns them."""
        now = time.monotonic() if now is None else now
        idle = []
        for st in self.studios()[1:]:
            if st.server.get_clients():
                self._last_seen[id(st)] = now
            elif now - self._last_seen.get(id(st), now) >= self.idle_stop_s:
                idle.append(st)
        for st in idle:
            log.info("workspace %s: no browser for %.0f s, stopping it", st.url, self.idle_stop_s)
            self.close(st)
        return idle

    def _reap_loop(self) -> None:
        while not self._stopping.wait(REAP_PERIOD_S):
            try:
                self.reap_idle()
            except Exception:  # keep reaping; the traceback goes to the log
                log.exception("reaping idle workspaces failed")
