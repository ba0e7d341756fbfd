"""What the commands share about their inputs: robots by name or ``--robot-file``, writable
outputs checked before long work starts, and argparse types that refuse what the stores cannot
hold (SQLite's integer range, text that is not UTF-8)."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from app.robot_options import robot_for
from engine.errors import StudioError
from engine.formats.document import document_from_dict
from engine.formats.native import read_motion_document
from engine.robot.registry import shipped_names

if TYPE_CHECKING:
    from engine.motion import Motion
    from engine.program import MotionDocument
    from engine.robot import Robot

SQLITE_INT_MIN, SQLITE_INT_MAX = -(2**63), 2**63 - 1


def robot_by_name(name: str, robot_file: str | None = None, sets: list[str] | None = None) -> Robot:
    """A registered robot by name, or variant ``name`` of ``robot_file`` (never a path by name),
    with the robot-model ``--set`` values ``sets``."""

    return robot_for(name, robot_file, sets)


def load_motion_and_robot(
    path: str | Path, robot_file: str | None = None, sets: list[str] | None = None
) -> tuple[Motion, Robot]:
    """A native motion file's drawn motion and its robot (see :func:`load_document_and_robot`)."""
    doc, robot = load_document_and_robot(path, robot_file, sets)
    return doc.drawn, robot


def load_document_and_robot(
    path: str | Path, robot_file: str | None = None, sets: list[str] | None = None
) -> tuple[MotionDocument, Robot]:
    """A native motion file (drawn motion + board program, if any) and its robot: the
    registered one it names, or the one of ``robot_file`` (overlay or table), with ``sets``."""

    data = read_motion_document(path)
    name = data.get("robot") if isinstance(data, dict) else None
    if robot_file or (isinstance(name, str) and name in shipped_names()):
        robot = robot_for(name, robot_file, sets)
    else:
        robot = None  # the reader names the problem with the file
    doc = document_from_dict(data, robot, source=str(path))
    return doc, robot if robot is not None else robot_by_name(doc.drawn.robot, None, sets)


def check_writable(path: str | Path | None, what: str = "output") -> None:
    """Refuse, before any work, an output whose folder is missing or not writable."""
    if path is None:
        return
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise StudioError(f"{what} {p}: is a directory, not a file")
    if not parent.is_dir():
        raise StudioError(f"{what} {p}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise StudioError(f"{what} {p}: folder {parent} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise StudioError(f"{what} {p}: file is not writable")


def utf8_text(value: str) -> str:
    """argparse type: text that UTF-8 can encode (a non-UTF-8 byte arrives as a surrogate)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        shown = value.encode("utf-8", "backslashreplace").decode("utf-8")
        raise argparse.ArgumentTypeError(f"{shown!r} is not UTF-8 text") from None
    return value


def int_in(low: int, high: int):
    """argparse type: an integer in [low, high] (ASCII digits; e.g. SQLite's 64-bit range)."""

    def parse(text: str) -> int:
        t = text.strip()
        body = t[1:] if t[:1] in "+-" else t
        if not (body.isascii() and body.isdigit()) or len(body) > 20:
            raise argparse.ArgumentTypeError(f"{text[:30]!r} is not an integer")
        v = int(t)
        if not low <= v <= high:
            raise argparse.ArgumentTypeError(f"{v} is outside {low}…{high}")
        return v

    parse.__name__ = "integer"
    return parse


def seconds(text: str) -> float:
    """argparse type: a finite duration > 0 and at most a day [s]."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:30]!r} is not a number of seconds") from None
    if not (math.isfinite(v) and 0 < v <= 86400.0):
        raise argparse.ArgumentTypeError(f"{v!r} s is outside (0, 86400] s")
    return v


def sqlite_int(text: str) -> int:
    """argparse type: an integer SQLite can store (−2⁶³ … 2⁶³−1)."""
    return int_in(SQLITE_INT_MIN, SQLITE_INT_MAX)(text)
