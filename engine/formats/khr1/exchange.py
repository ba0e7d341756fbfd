"""Export and import by format name: the one entry point the commands and the studio use."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import FormatError
from engine.fileio import write_atomic_files
from engine.formats.document import load_document
from engine.formats.khr1.fileio import decode_text, read_guarded
from engine.formats.khr1.hth_csv import hth_csv_files, parse_hth_csv, read_hth_csv
from engine.formats.khr1.quantise import (
    FORMAT_BOARD,
    BoardPoses,
    QuantiseReport,
    quantise_motion,
    resolve,
)
from engine.formats.khr1.rcb1_protocol import (
    N_SLOTS,
    SET_MOTION_POS,
    parse_upload,
    rcb1_upload_bytes,
    read_rcb1_upload,
)
from engine.formats.khr1.rcb1_serial import upload
from engine.formats.khr1.rcb3 import rcb3_bytes, read_rcb3
from engine.motion import Motion
from engine.program import program_status
from engine.robot import load_robot

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike
    from engine.program import MotionDocument
    from engine.robot import Robot


FORMATS = tuple(sorted(FORMAT_BOARD))  # hth-csv, rcb1-upload, rcb3
SUFFIXES = {".csv": "hth-csv", ".rcb": "rcb3", ".rcb1": "rcb1-upload", ".bin": "rcb1-upload"}
SUFFIX_OF = {"hth-csv": ".csv", "rcb3": ".RCB", "rcb1-upload": ".rcb1"}


def export_motion(
    motion: Motion,
    robot: RobotLike,
    fmt: str,
    path: str | Path,
    home: HomeLike = None,
    profile: ProfileLike = None,
    slot: int = 0,
    split: bool = False,
) -> tuple[list[Path], QuantiseReport]:
    """Write ``motion`` to ``path`` in ``fmt``; returns the files written and the report.

    ``slot`` is the RCB-1 motion slot of ``rcb1-upload``; ``split`` lets ``hth-csv`` write more
    than 100 poses as several files. Nothing is written if anything fails.
    """
    files, report = export_files(motion, robot, fmt, path, home, profile, slot, split)
    return write_atomic_files(files, FormatError), report


def export_files(
    motion: Motion,
    robot: RobotLike,
    fmt: str,
    path: str | Path,
    home: HomeLike = None,
    profile: ProfileLike = None,
    slot: int = 0,
    split: bool = False,
) -> tuple[dict[Path, bytes], QuantiseReport]:
    """The file(s) an export of ``motion`` to ``path`` in ``fmt`` consists of (path → bytes),
    and the report; writes nothing (the studio offers the bytes as a download)."""
    if fmt == "hth-csv":
        return hth_csv_files(motion, robot, path, home, profile, split=split)
    if fmt == "rcb3":
        data, report = rcb3_bytes(motion, robot, home, profile)
        return {Path(path): data}, report
    if fmt == "rcb1-upload":
        data, report = rcb1_upload_bytes(motion, robot, slot, home, profile)
        return {Path(path): data}, report
    raise FormatError(f"unknown export format {fmt!r}; formats: {list(FORMATS)}")


def export_bytes(
    motion: Motion,
    robot: RobotLike,
    fmt: str,
    home: HomeLike = None,
    profile: ProfileLike = None,
    slot: int = 0,
    split: bool = False,
) -> tuple[dict[str, bytes], QuantiseReport]:
    """File name → content of the export of ``motion`` (named after it), and the report."""
    name = f"{motion.name or 'motion'}{SUFFIX_OF.get(fmt, '')}"
    files, report = export_files(motion, robot, fmt, name, home, profile, slot, split)
    return {p.name: data for p, data in files.items()}, report


def document_upload_poses(
    doc: MotionDocument, robot: Robot, home: HomeLike = None, profile: ProfileLike = None
) -> BoardPoses:
    """The RCB-1 poses to upload of a native document: its fresh program, else its drawn motion."""

    fresh = program_status(doc, robot, "rcb1-upload", profile).fresh
    motion = doc.program.motion if fresh and doc.program is not None else doc.drawn
    return quantise_motion(motion, robot, "rcb1-upload", profile, home)[1].poses


def board_poses_for_upload(
    path: str | Path,
    robot_name: str = "khr1",
    home: HomeLike = None,
    profile: ProfileLike = None,
    robot: Robot | None = None,
) -> BoardPoses:
    """The RCB-1 poses to upload from a native motion (its fresh program, else its drawn motion),
    an HTH CSV or an upload stream file; ``robot`` (default: the one named) is the robot's model."""

    path = Path(path)
    if path.suffix.lower() == ".json":
        doc = load_document(path, robot)
        return document_upload_poses(doc, robot or load_robot(doc.drawn.robot), home, profile)
    fmt = detect_format(path)
    if fmt == "rcb1-upload":
        return parse_upload(read_guarded(path), str(path)).poses
    if fmt == "hth-csv":
        cmap, prof = resolve(robot or load_robot(robot_name), "hth-csv", profile, home)
        return parse_hth_csv(decode_text(read_guarded(path), path, "ascii"), cmap, prof, str(path))
    raise FormatError(f"{path}: an .RCB is for the RCB-3; the RCB-1 takes .json, .csv or a stream")


def detect_format(path: str | Path) -> str:
    """The format of the file at ``path``, by its suffix, else by its first bytes."""
    path = Path(path)
    fmt = SUFFIXES.get(path.suffix.lower())
    if fmt:
        return fmt
    head = read_guarded(path)[:64]
    if head[:1] == bytes([SET_MOTION_POS]):
        return "rcb1-upload"
    if head.lstrip().startswith(b"[GraphicalEdit]"):
        return "rcb3"
    if b"," in head:
        return "hth-csv"
    raise FormatError(f"{path}: cannot tell the format; pass --format ({', '.join(FORMATS)})")


def import_motion(
    path: str | Path,
    robot: RobotLike,
    fmt: str | None = None,
    home: HomeLike = None,
    profile: ProfileLike = None,
):
    """The motion stored in the board file at ``path`` (format detected unless given)."""
    fmt = fmt or detect_format(path)
    if fmt == "hth-csv":
        return read_hth_csv(path, robot, home, profile)
    if fmt == "rcb3":
        return read_rcb3(path, robot, home, profile)
    if fmt == "rcb1-upload":
        return read_rcb1_upload(path, robot, home, profile)
    raise FormatError(f"unknown import format {fmt!r}; formats: {list(FORMATS)}")


def upload_poses(
    port: str, poses: BoardPoses, slot: int, verify: bool = True, timeout_s: float = 0.25
) -> int:
    """Send ``poses`` into RCB-1 motion ``slot`` over the serial ``port``; frames sent."""

    return upload(port, poses, slot, verify=verify, timeout_s=timeout_s)


__all__ = [
    "FORMATS",
    "N_SLOTS",
    "board_poses_for_upload",
    "detect_format",
    "export_bytes",
    "export_files",
    "export_motion",
    "import_motion",
    "upload_poses",
]
