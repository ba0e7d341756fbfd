"""`gaitstudio library`: the motion library of the data directory (docs/library.md).

list, add (a motion file), get (a copy out), new, duplicate, rename, delete (to the trash),
trash, restore, slot (an RCB-1 board slot 0…39), export (every slotted motion, all files or none)
and upload (every slotted motion into its slot). Bad names, taken names or slots exit 2.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from app.commands import help_of
from app.inputs import check_writable, load_document_and_robot, robot_by_name, seconds
from app.output import print_json, print_table
from app.robot_options import add_robot_options, robot_for
from engine import library_set
from engine.errors import LibraryError
from engine.fileio import write_atomic
from engine.formats.document import document_text
from engine.formats.khr1.exchange import FORMATS, N_SLOTS
from engine.library import Library
from engine.motion import Motion
from engine.program import MotionDocument


def register(sub: argparse._SubParsersAction) -> None:
    """Add `library …` to the command line."""
    p = sub.add_parser("library", help=help_of("library"))
    lsub = p.add_subparsers(dest="library_command", metavar="ACTION")
    lsub.required = True
    ls = lsub.add_parser("list", help="the motions, their slots and the trash")
    ls.add_argument("--json", action="store_true", help="print them as JSON")
    ls.set_defaults(func=cmd_list)
    add = lsub.add_parser("add", help="save a motion file into the library")
    add.add_argument("file", help="native motion file (.json)")
    add.add_argument("--name", help="its library name (default: the motion's name)")
    add.add_argument("--replace", action="store_true", help="replace a motion of that name")
    add_robot_options(add, sets=False)
    add.set_defaults(func=cmd_add)
    get = lsub.add_parser("get", help="write a library motion to a file")
    get.add_argument("name")
    get.add_argument("-o", "--output", required=True, help="motion file to write (JSON)")
    get.set_defaults(func=cmd_get)
    new = lsub.add_parser("new", help="a new motion: the home pose twice")
    new.add_argument("name")
    new.add_argument("--robot", default="khr1-21", help="robot variant (default khr1-21)")
    new.set_defaults(func=cmd_new)
    for action, text in (("duplicate", "copy a motion"), ("rename", "rename a motion")):
        a = lsub.add_parser(action, help=text)
        a.add_argument("name")
        a.add_argument("new_name")
        a.set_defaults(func=cmd_two_names, action=action)
    rm = lsub.add_parser("delete", help="move a motion to the trash (restore brings it back)")
    rm.add_argument("name")
    rm.set_defaults(func=cmd_delete)
    rs = lsub.add_parser("restore", help="bring a deleted motion back (its id from `list`)")
    rs.add_argument("id", help="trash id")
    rs.add_argument("--name", help="restore under this name")
    rs.set_defaults(func=cmd_restore)
    sl = lsub.add_parser("slot", help=f"assign an RCB-1 slot 0…{N_SLOTS - 1} ('none' frees it)")
    sl.add_argument("name")
    sl.add_argument("slot", help=f"0…{N_SLOTS - 1} or none")
    sl.set_defaults(func=cmd_slot)
    ex = lsub.add_parser("export", help="export every motion with a slot into a folder")
    ex.add_argument("--format", "-f", required=True, choices=FORMATS, help="board format")
    ex.add_argument("-o", "--output", required=True, help="folder to write into")
    _board_options(ex)
    ex.set_defaults(func=cmd_export)
    up = lsub.add_parser("upload", help="upload every motion with a slot into its RCB-1 slot")
    up.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
    up.add_argument("--no-verify", action="store_true", help="do not read the slots back")
    up.add_argument("--timeout", type=seconds, default=0.25, help="reply timeout per frame [s]")
    _board_options(up)
    up.set_defaults(func=cmd_upload)


def _board_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--home", help="home file (TOML) of your trimmed robot; factory if omitted")
    p.add_argument("--profile", help="timing profile: shipped name or TOML file (board default)")
    add_robot_options(p, sets=False)


def _library(args: argparse.Namespace) -> Library:
    return Library.in_data_dir(args.data_dir)


def cmd_list(args: argparse.Namespace) -> int:
    """Print the motions (name, slot, robot, phases, duration, program) and the trash."""
    lib = _library(args)
    entries, trash = lib.list(), lib.trash()
    if args.json:
        print_json({
            "library": str(lib.root),
            "motions": [{"name": e.name, "slot": e.slot, "robot": e.robot, "phases": e.phases,
                         "duration": e.duration_s, "program": e.has_program} for e in entries],
            "trash": [{"id": t.id, "name": t.name, "slot": t.slot, "deleted": t.deleted}
                      for t in trash],
        }, out=sys.stdout)  # fmt: skip
        return 0
    sys.stdout.write(f"library {lib.root}: {len(entries)} motion(s)\n")
    rows = [[e.name, "" if e.slot is None else e.slot, e.robot, e.phases, f"{e.duration_s:.2f}",
             "yes" if e.has_program else ""] for e in entries]  # fmt: skip
    if rows:
        print_table(["name", "slot", "robot", "phases", "duration s", "program"], rows,
                    out=sys.stdout)  # fmt: skip
    if trash:
        sys.stdout.write("\ntrash (gaitstudio library restore ID)\n")
        print_table(["id", "name", "slot", "deleted"],
                    [[t.id, t.name, t.slot, t.deleted] for t in trash], out=sys.stdout)  # fmt: skip
    return 0


def cmd_add(args: argparse.Namespace) -> int:
    """Save a motion file (drawn motion and program) into the library."""
    doc, robot = load_document_and_robot(args.file, args.robot_file)
    lib = _library(args)
    name = args.name or doc.drawn.name
    if not name:
        raise LibraryError(f"{args.file}: the motion has no name; give --name")
    path = (lib.save if args.replace else lib.new)(name, doc, robot)
    sys.stdout.write(f"added {name!r} ({path})\n")
    return 0


def cmd_get(args: argparse.Namespace) -> int:
    """Write a library motion to a file."""
    check_writable(args.output, "-o")
    doc = _library(args).open(args.name)
    write_atomic(args.output, document_text(doc, None, args.output), LibraryError)
    sys.stdout.write(f"wrote {args.output}: {args.name!r}\n")
    return 0


def cmd_new(args: argparse.Namespace) -> int:
    """A new motion: the robot's home pose twice, one 0.5 s phase on the left foot."""
    robot = robot_by_name(args.robot)
    home = np.array(robot.joints.home)
    m = Motion(robot.name, robot.joints.names, np.stack([home, home]), [0.5], ("left_foot",))
    _library(args).new(args.name, MotionDocument(m), robot)
    sys.stdout.write(f"new motion {args.name!r} for {robot.name}\n")
    return 0


def cmd_two_names(args: argparse.Namespace) -> int:
    """Duplicate or rename."""
    getattr(_library(args), args.action)(args.name, args.new_name)
    sys.stdout.write(
        f"{args.action}d {args.name!r} as {args.new_name!r}\n".replace("ed as", "d as")
    )
    return 0


def cmd_delete(args: argparse.Namespace) -> int:
    """Move a motion to the trash."""
    t = _library(args).delete(args.name)
    sys.stdout.write(f"deleted {t.name!r}; restore with: gaitstudio library restore {t.id}\n")
    return 0


def cmd_restore(args: argparse.Namespace) -> int:
    """Bring a deleted motion back."""
    name = _library(args).restore(args.id, args.name)
    sys.stdout.write(f"restored {name!r}\n")
    return 0


def cmd_slot(args: argparse.Namespace) -> int:
    """Assign or free a board slot."""
    text = args.slot.strip().lower()
    if text == "none":
        slot = None
    else:
        try:
            slot = int(text)
        except ValueError:
            raise LibraryError(f"slot must be 0…{N_SLOTS - 1} or none, got {args.slot!r}") from None
    _library(args).set_slot(args.name, slot)
    sys.stdout.write(f"{args.name!r}: slot {'none' if slot is None else slot}\n")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Export every slotted motion into the folder, all files or none."""
    files = library_set.export_set(_library(args), args.format, args.output, _robots(args),
                                   args.home, args.profile)  # fmt: skip
    for f in files:
        sys.stdout.write(f"wrote {f}\n")
    return 0


def cmd_upload(args: argparse.Namespace) -> int:
    """Upload every slotted motion into its slot."""
    done = library_set.upload_set(_library(args), args.port, _robots(args), args.home,
                                  args.profile, not args.no_verify, args.timeout)  # fmt: skip
    for slot, n in done.items():
        sys.stdout.write(f"uploaded {n} poses to slot {slot}\n")
    return 0


def _robots(args: argparse.Namespace):
    return lambda name: robot_for(name, args.robot_file, None)
