"""Export and import by format name: the one entry point the commands and the studio use."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import FormatError
from engine.formats.khr1.fileio import read_guarded
from engine.formats.khr1.hth_csv import read_hth_csv, write_hth_csv
from engine.formats.khr1.quantise import FORMAT_BOARD, QuantiseReport
from engine.formats.khr1.rcb1_protocol import SET_MOTION_POS, read_rcb1_upload, write_rcb1_upload
from engine.formats.khr1.rcb3 import read_rcb3, write_rcb3
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike


FORMATS = tuple(sorted(FORMAT_BOARD))  # hth-csv, rcb1-upload, rcb3
SUFFIXES = {".csv": "hth-csv", ".rcb": "rcb3", ".rcb1": "rcb1-upload", ".bin": "rcb1-upload"}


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
    if fmt == "hth-csv":
        return write_hth_csv(motion, robot, path, home, profile, split=split)
    if fmt == "rcb3":
        return write_rcb3(motion, robot, path, home, profile)
    if fmt == "rcb1-upload":
        return write_rcb1_upload(motion, robot, path, slot, home, profile)
    raise FormatError(f"unknown export format {fmt!r}; formats: {list(FORMATS)}")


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
