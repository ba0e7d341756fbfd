"""The motion library: many named motion documents in the data directory, each with an optional
RCB-1 board slot and a trash to recover deleted ones (the whole set is exported or uploaded at once
by engine/library_set.py).

Layout (docs/library.md)::

    <data dir>/library/index.json            {"format": "gaitstudio-library", "version": 1,
                                               "slots": {"walk": 3, …},
                                               "trash": {"<id>": {"name", "slot", "deleted"}}}
    <data dir>/library/motions/<name>.json   native motion documents (drawn motion + program)
    <data dir>/library/trash/<id>.json       deleted documents, until restored

Every write goes through :mod:`engine.fileio` (a new file and the index in one all-or-none
write); a move (rename, delete, restore) first writes the new place and the index, then removes
the old file, so an interruption leaves a copy, never a loss. Names are refused unless they are
1–80 characters of text without control characters or ``/ \\ : * ? " < > |``, not starting with a
dot or a space, not ending with a space or a dot, and unique regardless of case. Board slots are
0…39 (RCB-1), at most one motion per slot. One process writes a library at a time (the studio or
a command); the calls of one :class:`Library` are serialised by a lock.
"""

from __future__ import annotations

import json
import logging
import os
import re
import threading
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from engine.errors import LibraryError, StudioError
from engine.fileio import write_atomic_files
from engine.formats.document import document_text, load_document
from engine.formats.khr1.rcb1_protocol import N_SLOTS
from engine.paths import data_dir
from engine.program import MotionDocument

if TYPE_CHECKING:
    from engine.robot import Robot

log = logging.getLogger(__name__)

FORMAT, VERSION = "gaitstudio-library", 1
MAX_NAME = 80
_BAD_CHARS = re.compile(r'[\x00-\x1f\x7f/\\:*?"<>|]')


@dataclass(frozen=True)
class Entry:
    """One motion of the library: its ``name``, board ``slot`` (0…39 or None), robot, phases,
    duration [s], whether it has a board program, and its file."""

    name: str
    slot: int | None
    robot: str
    phases: int
    duration_s: float
    has_program: bool
    path: Path


@dataclass(frozen=True)
class TrashEntry:
    """A deleted motion: its trash ``id``, former name and slot, when it was deleted (ISO UTC)."""

    id: str
    name: str
    slot: int | None
    deleted: str


def check_name(name: Any, what: str = "motion name") -> str:
    """``name`` if it is a valid library name, else LibraryError saying why."""
    if not isinstance(name, str):
        raise LibraryError(f"{what} must be text, got {type(name).__name__}")
    shown = repr(name[:40])
    if not name or len(name) > MAX_NAME:
        raise LibraryError(f"{what} must be 1…{MAX_NAME} characters, got {len(name)}")
    bad = _BAD_CHARS.search(name)
    if bad:
        raise LibraryError(f"{what} {shown} contains {bad.group()!r}, which a name cannot hold")
    if name[0] in ". " or name[-1] in ". ":
        raise LibraryError(f"{what} {shown} must not start with a dot or a space, nor end with one")
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        raise LibraryError(f"{what} {shown} is not text (a lone surrogate)") from None
    return name


def check_slot(slot: Any) -> int | None:
    """``slot`` if it is None or an RCB-1 motion slot 0…39, else LibraryError."""
    if slot is None:
        return None
    if isinstance(slot, bool) or not isinstance(slot, int) or not 0 <= slot < N_SLOTS:
        raise LibraryError(f"a board slot is a whole number 0…{N_SLOTS - 1}, got {slot!r}")
    return slot


class Library:
    """The motion library under ``root`` (created on the first write)."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)
        self._lock = threading.RLock()

    @classmethod
    def in_data_dir(cls, directory: str | os.PathLike | None = None) -> Library:
        """The library of the data directory (``--data-dir``, ``$GAITSTUDIO_DATA``, the user's)."""
        return cls(data_dir(directory) / "library")

    # --- reading ---------------------------------------------------------------------------------

    def names(self) -> list[str]:
        """The motions' names, sorted (case-insensitively)."""
        folder = self.root / "motions"
        if not folder.is_dir():
            return []
        names = [p.stem for p in folder.glob("*.json") if not p.name.startswith(".")]
        return sorted(names, key=lambda n: (n.casefold(), n))

    def list(self, robot: Robot | None = None) -> list[Entry]:
        """Every motion with its slot and summary; an unreadable file is listed as robot '?'."""
        with self._lock:
            slots = self._index()["slots"]
            out = []
            for name in self.names():
                path = self._path(name)
                try:
                    doc = load_document(path, robot)
                    m = doc.drawn
                    out.append(Entry(name, slots.get(name), m.robot, m.n_phases, m.duration,
                                     doc.program is not None, path))  # fmt: skip
                except (StudioError, OSError) as e:  # a broken file or an unknown robot: listed
                    log.warning("library: %s: %s", path, e)
                    out.append(Entry(name, slots.get(name), "?", 0, 0.0, False, path))
            return out

    def open(self, name: str, robot: Robot | None = None) -> MotionDocument:
        """The document saved as ``name`` (LibraryError if there is none)."""
        with self._lock:
            return load_document(self._existing(name), robot)

    def slots(self) -> dict[int, str]:
        """Board slot → motion name, sorted by slot."""
        with self._lock:
            return {s: n for n, s in sorted(self._index()["slots"].items(), key=lambda x: x[1])}

    def trash(self) -> list[TrashEntry]:
        """The deleted motions that can be restored, newest first."""
        with self._lock:
            items = self._index()["trash"].items()
            out = [TrashEntry(i, t["name"], t.get("slot"), t["deleted"]) for i, t in items]
            return sorted(out, key=lambda t: t.deleted, reverse=True)

    # --- writing ---------------------------------------------------------------------------------

    def save(self, name: str, doc: MotionDocument, robot: Robot | None = None) -> Path:
        """Save ``doc`` as ``name`` (a new motion, or replacing the one of that name); its drawn
        motion takes the name. Validated first: nothing is written if it is not valid."""
        name = check_name(name)
        with self._lock:
            clash = self._case_clash(name)
            if clash is not None and clash != name:
                raise LibraryError(f"a motion named {clash!r} exists (names differ only in case)")
            data = document_text(_named(doc, name), robot, name)
            path = self._path(name)
            self._write({path: data})
            log.info("library: saved %r", name)
            return path

    def new(self, name: str, doc: MotionDocument, robot: Robot | None = None) -> Path:
        """Save ``doc`` as a new motion ``name``; refused if the name is taken."""
        with self._lock:
            self._free(check_name(name))
            return self.save(name, doc, robot)

    def duplicate(self, name: str, new_name: str) -> Path:
        """Copy motion ``name`` as ``new_name`` (without its slot: slots are unique)."""
        with self._lock:
            doc = load_document(self._existing(name))
            self._free(check_name(new_name, "new name"))
            return self.save(new_name, doc)

    def rename(self, name: str, new_name: str) -> Path:
        """Rename motion ``name`` to ``new_name``; its slot goes with it."""
        with self._lock:
            old = self._existing(name)
            new_name = check_name(new_name, "new name")
            if new_name == name:
                return old
            clash = self._case_clash(new_name)
            if clash is not None and clash != name:
                raise LibraryError(f"a motion named {clash!r} exists; choose another name")
            doc = load_document(old)
            index = self._index()
            if name in index["slots"]:
                index["slots"][new_name] = index["slots"].pop(name)
            new = self._path(new_name)
            data = document_text(_named(doc, new_name), None, new_name)
            self._write({new: data}, index)
            if new.name != old.name:  # on a case-insensitive disk the rename replaced it
                old.unlink(missing_ok=True)
            log.info("library: renamed %r to %r", name, new_name)
            return new

    def delete(self, name: str) -> TrashEntry:
        """Move motion ``name`` to the trash (its slot is freed and remembered for restore)."""
        with self._lock:
            old = self._existing(name)
            index = self._index()
            now = datetime.now(UTC)
            trash_id = now.strftime("%Y%m%dT%H%M%S%fZ")
            while trash_id in index["trash"]:
                trash_id += "x"
            slot = index["slots"].pop(name, None)
            entry = TrashEntry(trash_id, name, slot, now.isoformat(timespec="seconds"))
            index["trash"][trash_id] = {"name": name, "slot": slot, "deleted": entry.deleted}
            self._write({self.root / "trash" / f"{trash_id}.json": old.read_bytes()}, index)
            old.unlink()
            log.info("library: deleted %r (trash %s)", name, trash_id)
            return entry

    def restore(self, trash_id: str, new_name: str | None = None) -> str:
        """Bring a deleted motion back (as ``new_name`` if given); its slot too if still free.
        Returns the name it has now; refused if that name is taken."""
        with self._lock:
            index = self._index()
            item = index["trash"].get(trash_id) if isinstance(trash_id, str) else None
            if item is None:
                known = ", ".join(index["trash"]) or "none"
                raise LibraryError(
                    f"no deleted motion {str(trash_id)[:40]!r} in the trash ({known})"
                )
            name = check_name(new_name if new_name is not None else item["name"])
            self._free(name)
            src = self.root / "trash" / f"{trash_id}.json"
            doc = load_document(src)
            del index["trash"][trash_id]
            slot = item.get("slot")
            if slot is not None and slot not in index["slots"].values():
                index["slots"][name] = slot
            self._write({self._path(name): document_text(_named(doc, name), None, name)}, index)
            src.unlink(missing_ok=True)
            log.info("library: restored %r", name)
            return name

    def set_slot(self, name: str, slot: int | None) -> None:
        """Assign board slot ``slot`` (0…39; None: none) to motion ``name``; refused if another
        motion holds that slot."""
        with self._lock:
            self._existing(name)
            slot = check_slot(slot)
            index = self._index()
            holder = next((n for n, s in index["slots"].items() if s == slot and n != name), None)
            if holder is not None:
                raise LibraryError(f"slot {slot} is taken by {holder!r}; free it first")
            index["slots"].pop(name, None)
            if slot is not None:
                index["slots"][name] = slot
            self._write({}, index)

    # --- internals -------------------------------------------------------------------------------

    def _path(self, name: str) -> Path:
        return self.root / "motions" / f"{name}.json"

    def _existing(self, name: str) -> Path:
        if not isinstance(name, str) or name not in self.names():
            raise LibraryError(f"no motion named {str(name)[:40]!r} in the library {self.root}")
        return self._path(name)

    def _case_clash(self, name: str) -> str | None:
        return next((n for n in self.names() if n.casefold() == name.casefold()), None)

    def _free(self, name: str) -> None:
        clash = self._case_clash(name)
        if clash is not None:
            raise LibraryError(f"a motion named {clash!r} exists; choose another name")

    def _index(self) -> dict[str, Any]:
        path = self.root / "index.json"
        if not path.is_file():
            return {"format": FORMAT, "version": VERSION, "slots": {}, "trash": {}}
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as e:
            raise LibraryError(f"{path}: not a library index: {e}") from e
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise LibraryError(f"{path}: not a library index (format {FORMAT!r} expected)")
        slots = data.get("slots", {})
        if not isinstance(slots, dict) or any(
            isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < N_SLOTS
            for s in slots.values()
        ):
            raise LibraryError(f"{path}: slots must map names to slot numbers 0…{N_SLOTS - 1}")
        if len(set(slots.values())) != len(slots):  # so a set has at most one motion per slot
            raise LibraryError(f"{path}: two motions hold the same board slot")
        trash = data.get("trash", {})
        if not isinstance(trash, dict):
            raise LibraryError(f"{path}: trash must be an object")
        return {"format": FORMAT, "version": VERSION, "slots": dict(slots), "trash": dict(trash)}

    def _write(self, files: dict[Path, str | bytes], index: dict | None = None) -> None:
        """Write ``files`` and the index (if given) all or none, creating the folders."""
        out: dict[Path, str | bytes] = dict(files)
        if index is not None:
            out[self.root / "index.json"] = json.dumps(index, indent=1, ensure_ascii=False) + "\n"
        for p in out:
            try:
                p.parent.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise LibraryError(f"library folder {p.parent} cannot be created: {e}") from e
        write_atomic_files(out, LibraryError)


def _named(doc: MotionDocument, name: str) -> MotionDocument:
    """``doc`` with its drawn motion named ``name`` (a program keeps its provenance)."""
    if doc.drawn.name == name:
        return doc
    return replace(doc, drawn=replace(doc.drawn, name=name))
