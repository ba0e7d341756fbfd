"""The studio's library and generator commands: the motion library of the data dir and *New from
generator*, over the studio's one shared Session (studio/session.py).

GUI callbacks (studio/panels/library.py) call these commands only. Opening a library motion,
generating one, mirroring or reversing the whole motion replaces the session's document by
``Session.open_bytes`` (one undoable step, validated like an upload). Before the document is
replaced, a document opened from (or saved to) the library that has been edited since is saved
back to its entry, so no edit is lost by opening another motion. Each command takes a lock;
library errors (bad or taken names, slots) are LibraryError and reach the browser as a notice.
With workspaces (studio/workspaces.py) every workspace's commands share one lock and one Library,
and a motion another workspace edits cannot be opened, saved over, renamed or deleted here.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from engine import motion_edit as edit
from engine.errors import LibraryError, MotionError
from engine.gaits.step import forward_step
from engine.gaits.walk import side_step, turn, walk
from engine.library import Entry, Library, TrashEntry
from engine.motion import Motion
from engine.paths import data_dir
from engine.program import MotionDocument
from studio import documents
from studio.session import Session

if TYPE_CHECKING:
    from studio.workspaces import Workspaces

log = logging.getLogger(__name__)

GAITS = ("walk", "turn", "side step", "forward step")


@dataclass(frozen=True)
class GaitRequest:
    """What *New from generator* asks for: ``gait`` (one of GAITS), steps, length [m], width [m]
    (None: the home pose's), angle [degrees, CCW positive], foot ('left'/'right'), phase time [s]
    (None: the defaults)."""

    gait: str
    steps: int = 4
    length: float = 0.03
    width: float | None = None
    angle_deg: float = 30.0
    foot: str = "left"
    phase_time: float | None = None


def generate(robot, req: GaitRequest) -> Motion:
    """The motion of ``req`` for ``robot`` (IK-solved; MotionError when it cannot be made)."""
    if req.gait == "walk":
        return walk(robot, req.steps, req.length, width=req.width, foot=req.foot,
                    phase_time=req.phase_time)  # fmt: skip
    if req.gait == "turn":
        return turn(robot, req.angle_deg, phase_time=req.phase_time)
    if req.gait == "side step":
        return side_step(robot, req.length, foot=req.foot, phase_time=req.phase_time)
    if req.gait == "forward step":
        return forward_step(robot, req.length, req.foot)
    raise MotionError(f"unknown gait {str(req.gait)[:40]!r}; gaits: {list(GAITS)}")


class LibraryCommands:
    """Library and generator commands over ``session``; ``library`` defaults to the data dir's
    (the ``workspaces``' shared one when given: their lock, one editor per motion)."""

    def __init__(
        self,
        session: Session,
        library: Library | None = None,
        directory=None,
        workspaces: Workspaces | None = None,
    ) -> None:
        self.session = session
        self.workspaces = workspaces
        shared = workspaces.library if workspaces is not None else None
        self.library = library or shared or Library(data_dir(directory, create=False) / "library")
        self.current: str | None = None  # the library motion being edited, if any
        self._saved: MotionDocument | None = None  # the document as last saved to ``current``
        self._lock = workspaces.lock if workspaces is not None else threading.RLock()
        self._listeners: list[Callable[[], None]] = []
        self.version = 0

    def subscribe(self, listener: Callable[[], None]) -> None:
        """Call ``listener()`` after every library change (from the thread that made it)."""
        self._listeners.append(listener)

    # --- reading ---------------------------------------------------------------------------------

    def entries(self) -> list[Entry]:
        """The library's motions (name, slot, robot, phases, duration), of any robot."""
        return self.library.list()

    def trash(self) -> list[TrashEntry]:
        """The deleted motions, newest first."""
        return self.library.trash()

    @property
    def root(self) -> Path:
        """The library's folder."""
        return self.library.root

    # --- library ---------------------------------------------------------------------------------

    def save_as(self, name: str) -> None:
        """Save the session's document as library motion ``name`` (new or replacing it)."""
        with self._lock:
            self._check_free(name)
            doc = self.session.document
            self.library.save(name, doc, self.session.robot)
            self.current, self._saved = name, doc
        self._changed()

    def new(self, name: str) -> None:
        """A new library motion ``name`` (the home pose twice), opened for editing."""
        with self._lock:
            doc = MotionDocument(documents.new_motion(self.session.robot))
            self.library.new(name, doc, self.session.robot)
            self._open_document(self.library.open(name, self.session.robot), name)
        self._changed()

    def open(self, name: str) -> None:
        """Open library motion ``name`` for editing (one undoable step)."""
        with self._lock:
            self._check_free(name)
            doc = self.library.open(name, self.session.robot)
            self._open_document(doc, name)
        self._changed()

    def duplicate(self, name: str, new_name: str) -> None:
        """Copy library motion ``name`` as ``new_name``."""
        with self._lock:
            self._save_back()
            self.library.duplicate(name, new_name)
        self._changed()

    def rename(self, name: str, new_name: str) -> None:
        """Rename library motion ``name``; the open one keeps being saved under its new name."""
        with self._lock:
            self._check_free(name)
            self._save_back()
            self.library.rename(name, new_name)
            if self.current == name:
                self.current = new_name
        self._changed()

    def delete(self, name: str) -> TrashEntry:
        """Move library motion ``name`` to the trash (restore brings it back)."""
        with self._lock:
            self._check_free(name)
            if self.current == name:
                self._save_back()
                self.current, self._saved = None, None
            entry = self.library.delete(name)
        self._changed()
        return entry

    def restore_last(self) -> str:
        """Bring the most recently deleted motion back; returns its name."""
        with self._lock:
            trash = self.library.trash()
            if not trash:
                raise LibraryError("the trash is empty: nothing to restore")
            name = self.library.restore(trash[0].id)
        self._changed()
        return name

    def set_slot(self, name: str, slot: int | None) -> None:
        """Assign RCB-1 board slot ``slot`` (0…39, None: none) to library motion ``name``."""
        with self._lock:
            self.library.set_slot(name, slot)
        self._changed()

    # --- workspaces -----------------------------------------------------------------------------

    def open_in_new_tab(self, name: str) -> tuple[str, bool]:
        """The URL of a workspace editing library motion ``name`` (started now: True; the one
        already editing it, maybe this one: False)."""
        if self.workspaces is None:
            raise LibraryError("this studio has no workspaces: open the motion here")
        self.library.open(name, self.session.robot)  # LibraryError if there is none
        return self.workspaces.open(name)

    def adopt(self, name: str) -> None:
        """The session's document is library motion ``name`` as just opened (a new workspace)."""
        with self._lock:
            self.current, self._saved = name, self.session.document
        self._changed()

    def save_back(self) -> None:
        """Save the document back to the library motion it came from if it was edited (the set's
        export and upload then send what the animator sees)."""
        with self._lock:
            self._save_back()

    def changed_elsewhere(self) -> None:
        """Another workspace changed the library: the listeners redraw."""
        for listener in list(self._listeners):
            listener()

    # --- new from generator, whole-motion edits --------------------------------------------------

    def generate(self, req: GaitRequest) -> None:
        """Replace the document by a generated gait (undoable; not yet in the library)."""
        motion = generate(self.session.robot, req)
        with self._lock:
            self._open_document(MotionDocument(motion), None)
        self._changed()

    def mirror(self) -> None:
        """The whole drawn motion mirrored left ↔ right, supports swapped (undoable)."""
        s = self.session
        self._replace_drawn(edit.mirror_motion(s.motion, s.mirror_map), "mirrored")

    def reverse(self) -> None:
        """The whole drawn motion played backwards (undoable)."""
        self._replace_drawn(edit.reverse_motion(self.session.motion), "reversed")

    # --- internals -------------------------------------------------------------------------------

    def _check_free(self, name: str) -> None:
        if self.workspaces is not None:
            self.workspaces.check_free(name, self.session)

    def _replace_drawn(self, motion: Motion, how: str) -> None:
        """A whole-motion edit: the drawn motion replaced, its (now unfit) program dropped."""
        with self._lock:
            motion = dataclasses.replace(motion, name=f"{motion.name or 'motion'} ({how})")
            self.session.open_bytes(documents.dump(MotionDocument(motion)), how)
        self._changed()

    def _open_document(self, doc: MotionDocument, name: str | None) -> None:
        self._save_back()
        self.session.open_bytes(documents.dump(doc), name or doc.drawn.name)
        self.current = name
        self._saved = self.session.document if name is not None else None

    def _save_back(self) -> None:
        """Save the session's document to the library motion it came from if it was edited."""
        if self.current is None or self.session.document is self._saved:
            return
        if self.current not in self.library.names():
            self.current, self._saved = None, None
            return
        doc = self.session.document
        self.library.save(self.current, doc, self.session.robot)
        self._saved = doc
        log.info("library: saved the edits of %r back", self.current)

    def _changed(self) -> None:
        self.version += 1
        self.changed_elsewhere()
        if self.workspaces is not None:
            self.workspaces.library_changed(self)
