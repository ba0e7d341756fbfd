"""Native format version 2: the drawn motion and its optional board program (dict ↔ domain).

The drawn motion is read and written by :mod:`engine.formats.native` exactly as in version 1;
version 2 adds one optional top-level object::

    "program": {"robot": "khr1-21", "parts": 4, "board_format": "hth-csv", "profile": "rcb1",
                "profile_hash": "sha256:…", "drawn_hash": "sha256:…", "model_hash": "sha256:…",
                "export_aware": true, "chi": 0.0051, "created": "2026-12-16T13:00:00Z",
                "settings": {…}, "keyframes": [{"angles": {…}}, {"tau": 0.15, …}, …]}

Its keyframes have the drawn keyframes' form (degrees by joint name; parts·K + 1 of them). A
version 1 file loads as drawn-only; save → load → save changes no byte.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.errors import FormatError, MotionError
from engine.fileio import write_atomic
from engine.formats import native
from engine.formats.khr1.quantise import FORMAT_BOARD
from engine.formats.khr1.timing import PROFILES_DIR, load_profile
from engine.motion import Motion, validate_motion
from engine.program import BoardProgram, MotionDocument, check_fits

if TYPE_CHECKING:
    from engine.robot import Robot

log = logging.getLogger(__name__)

_PROGRAM_FIELDS = (
    "robot",
    "parts",
    "board_format",
    "profile",
    "profile_hash",
    "drawn_hash",
    "model_hash",
    "export_aware",
    "chi",
    "created",
    "settings",
    "keyframes",
)


def document_to_dict(doc: MotionDocument) -> dict[str, Any]:
    """The native version 2 document of ``doc`` (the drawn motion, then its program if any)."""
    out = native.motion_to_dict(doc.drawn)
    p = doc.program
    if p is not None:
        keyframes = native.motion_to_dict(p.motion)["keyframes"]
        out["program"] = {
            "robot": p.motion.robot,
            "parts": p.parts,
            "board_format": p.board_format,
            "profile": p.profile,
            "profile_hash": p.profile_hash,
            "drawn_hash": p.drawn_hash,
            "model_hash": p.model_hash,
            "export_aware": p.export_aware,
            "chi": p.chi,
            "created": p.created,
            "settings": dict(p.settings),
            "keyframes": keyframes,
        }
    return out


def document_from_dict(
    data: Any, robot: Robot | None = None, source: str = "<motion>"
) -> MotionDocument:
    """Parse a native document (version 1 or 2) into the drawn motion and its program.

    Raises:
        FormatError: malformed document or program (missing/unknown fields, wrong types).
        MotionError: a program that does not fit: another robot, other joints, phases or
            supports that do not match the drawn motion, angles outside the limits.
    """
    if robot is None and isinstance(data, dict) and isinstance(data.get("robot"), str):
        robot = native._robot_for(data["robot"], None, source)
    drawn = native.motion_from_dict(data, robot, source)
    if "program" not in data:
        return MotionDocument(drawn)
    if data["version"] < 2:
        raise FormatError(f"{source}: program: version 1 documents have no program")
    return MotionDocument(drawn, _program_from_dict(data["program"], drawn, robot, source))


def load_document(path: str | Path, robot: Robot | None = None) -> MotionDocument:
    """Read a native motion file (version 1 or 2) with its board program if it has one."""
    path = Path(path)
    return document_from_dict(native.read_motion_document(path), robot, source=str(path))


def document_text(doc: MotionDocument, robot: Robot | None = None, source: str = "") -> str:
    """The file text of ``doc`` (validated first); errors start with ``source``."""
    where = f"{source}: " if source else ""
    robot = native._robot_for(doc.drawn.robot, robot, source or "<motion>")
    try:
        validate_motion(doc.drawn, robot)
        if doc.program is not None:
            check_fits(doc.program, doc.drawn)
            validate_motion(doc.program.motion, robot)
    except MotionError as e:
        raise MotionError(f"{where}not saved: {e}") from e
    try:
        text = json.dumps(document_to_dict(doc), indent=2, ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise FormatError(f"{where}not saved: the document cannot be written as JSON: {e}") from e
    return text + "\n"


def save_document(doc: MotionDocument, path: str | Path, robot: Robot | None = None) -> None:
    """Validate ``doc`` and write it atomically to ``path`` (a failure keeps the old file)."""
    path = Path(path)
    write_atomic(path, document_text(doc, robot, str(path)), FormatError)
    extra = (
        "" if doc.program is None else f" with a program of {doc.program.motion.n_phases} phases"
    )
    log.info("saved motion %r%s to %s", doc.drawn.name, extra, path)


def _program_from_dict(data: Any, drawn: Motion, robot: Robot | None, source: str) -> BoardProgram:
    where = f"{source}: program"
    if not isinstance(data, dict):
        raise FormatError(f"{where}: expected an object, got {type(data).__name__}")
    missing = [k for k in _PROGRAM_FIELDS if k not in data]
    unknown = sorted(set(data) - set(_PROGRAM_FIELDS))
    if missing or unknown:
        raise FormatError(f"{where}: missing field(s) {missing}, unknown field(s) {unknown}")
    kinds = {"robot": str, "board_format": str, "profile": str, "profile_hash": str}
    kinds |= {"drawn_hash": str, "model_hash": str, "created": str, "settings": dict}
    for key, kind in kinds.items():
        if not isinstance(data[key], kind):
            raise FormatError(f"{where}: {key}: expected {kind.__name__}, got {data[key]!r}")
    parts = data["parts"]
    if not isinstance(parts, int) or isinstance(parts, bool) or parts < 1:
        raise FormatError(f"{where}: parts: expected an integer >= 1, got {parts!r}")
    if not isinstance(data["export_aware"], bool):
        raise FormatError(f"{where}: export_aware: expected true or false")
    chi = data["chi"]
    if chi is not None:
        chi = native._number(chi, f"{where}: chi")
    if data["robot"] != drawn.robot:
        raise MotionError(
            f"{where}: made for robot {data['robot']!r}, the motion is for {drawn.robot!r}"
        )
    theta, tau, support = native._parse_keyframes(data["keyframes"], drawn.joints, where)
    try:
        motion = Motion(
            robot=drawn.robot,
            joints=drawn.joints,
            theta=np.radians(theta),
            tau=tau,
            support=support,
            order=drawn.order,
            name=drawn.name,
        )
    except MotionError as e:
        raise MotionError(f"{where}: {e}") from e
    program = BoardProgram(
        motion=motion,
        parts=parts,
        board_format=data["board_format"],
        profile=data["profile"],
        profile_hash=data["profile_hash"],
        drawn_hash=data["drawn_hash"],
        model_hash=data["model_hash"],
        export_aware=data["export_aware"],
        chi=chi,
        settings=data["settings"],
        created=data["created"],
    )
    try:
        check_fits(program, drawn)
        validate_motion(motion, robot or native._robot_for(drawn.robot, None, source))
        _check_profile(program)
    except MotionError as e:
        text = str(e)
        raise MotionError(
            f"{source}: {text}" if text.startswith("program") else f"{where}: {text}"
        ) from e
    return program


def _check_profile(program: BoardProgram) -> None:
    """A shipped profile of another board than the program's format does not fit."""

    if not (PROFILES_DIR / f"{program.profile}.toml").is_file():
        return  # a user's profile file: it may live elsewhere; staleness compares its hash
    board = load_profile(program.profile).board
    if board != FORMAT_BOARD[program.board_format]:
        raise MotionError(
            f"program: timing profile {program.profile!r} is for the {board} board, "
            f"format {program.board_format} plays on the {FORMAT_BOARD[program.board_format]}"
        )
