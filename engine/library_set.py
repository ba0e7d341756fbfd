"""The library's whole set: every motion with a board slot, exported (as bytes in memory, or into a
folder, all files or none) or uploaded each into its RCB-1 slot (docs/library.md).

The set is bounded before anything is exported: at most ``N_SLOTS`` (40) motions, one per slot
0…39 (the index is checked on every read, engine/library.py), each a validated document of at
most ``engine.formats.native.MAX_FILE_BYTES``; the exported files together are at most
:data:`MAX_SET_BYTES` (refused past it, before more is built).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import FormatError, LibraryError
from engine.fileio import write_atomic_files
from engine.formats.khr1.exchange import FORMATS, SUFFIX_OF, document_upload_poses, export_files
from engine.formats.khr1.exchange import upload_poses as send_poses

if TYPE_CHECKING:
    from engine.library import Library
    from engine.robot import Robot

log = logging.getLogger(__name__)

MAX_SET_BYTES = 64 << 20  # bytes: the files of one exported set together (40 slots of ≤ 1.6 MiB)


@dataclass(frozen=True)
class SetExport:
    """An exported set: file name (``<slot:02d> <name><suffix>``, ``_1``, ``_2``… before the
    suffix when an hth-csv motion is split) → content, in slot order; the motions by slot; and
    the export's warnings as ``"<name>: <warning>"`` (a stale program, an unplayable time)."""

    files: dict[str, bytes]
    slots: dict[int, str]
    warnings: tuple[str, ...]


def set_slots(library: Library) -> dict[int, str]:
    """Slot → name of every motion with a board slot; LibraryError if there is none."""
    slots = library.slots()
    if not slots:
        raise LibraryError("no motion of the library has a board slot; assign slots first")
    return slots


def export_set_bytes(
    library: Library, fmt: str, robots: Callable[[str], Robot], home=None, profile=None
) -> SetExport:
    """Every slotted motion of ``library`` exported in ``fmt`` (its fresh program, else its drawn
    motion, as ``gaitstudio export`` chooses), in memory; ``robots`` gives a robot name's Robot."""
    from engine.enhance.program import check_export  # noqa: PLC0415 - the enhancer is heavy

    if fmt not in FORMATS:
        raise LibraryError(f"unknown set export format {str(fmt)[:40]!r}; formats: {list(FORMATS)}")
    slots = set_slots(library)
    files: dict[str, bytes] = {}
    warnings: list[str] = []
    total = 0
    for slot, name in slots.items():
        doc = library.open(name)
        robot = robots(doc.drawn.robot)
        check = check_export(robot, doc, fmt, profile, home)
        for line in check.warnings:
            log.warning("%s: %s", name, line)
            warnings.append(f"{name}: {line}")
        target = f"{slot:02d} {name}{SUFFIX_OF.get(fmt, '')}"
        out, _ = export_files(check.motion, robot, fmt, target, home, profile, slot, True)
        for path, data in out.items():
            total += len(data)
            if total > MAX_SET_BYTES:
                raise LibraryError(
                    f"the set's files exceed {MAX_SET_BYTES >> 20} MiB at slot {slot} ({name!r}); "
                    "export fewer or shorter motions"
                )
            files[Path(path).name] = data
    return SetExport(files, slots, tuple(warnings))


def export_set(
    library: Library,
    fmt: str,
    folder: str | os.PathLike,
    robots: Callable[[str], Robot],
    home=None,
    profile=None,
) -> list[Path]:
    """:func:`export_set_bytes` written into the existing ``folder``, all files or none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise LibraryError(f"export folder {folder} does not exist")
    exported = export_set_bytes(library, fmt, robots, home, profile)
    return write_atomic_files({folder / n: d for n, d in exported.files.items()}, FormatError)


def upload_set(
    library: Library,
    port: str,
    robots: Callable[[str], Robot],
    home=None,
    profile=None,
    verify: bool = True,
    timeout_s: float = 0.25,
) -> dict[int, int]:
    """Upload every slotted motion into its RCB-1 slot over serial ``port`` (reply timeout
    ``timeout_s`` [s] per frame); slot → poses sent. Every motion is quantised before the first
    frame is sent, so a motion that cannot be exported sends nothing."""
    plan = []
    for slot, name in set_slots(library).items():
        doc = library.open(name)
        plan.append((slot, document_upload_poses(doc, robots(doc.drawn.robot), home, profile)))
    done = {}
    for slot, poses in plan:
        send_poses(port, poses, slot, verify=verify, timeout_s=timeout_s)
        done[slot] = int(poses.values.shape[0])
    return done
