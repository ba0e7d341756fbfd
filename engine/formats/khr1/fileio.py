"""Safe file access for the board formats: atomic writes and guarded reads."""

from __future__ import annotations

import re
from pathlib import Path

from engine.errors import FormatError
from engine.fileio import write_atomic_files

MAX_FILE_BYTES = 1 << 20  # 1 MiB: far above any 100-pose board file
MAX_INT_DIGITS = 9  # board numbers are at most 65535; anything longer is not a board file
_BOARD_INT = re.compile(rf"[+-]?[0-9]{{1,{MAX_INT_DIGITS}}}", re.ASCII)


def board_int(text: str) -> int | None:
    """The integer of a board file's field (ASCII digits, optional sign, ≤ 9 digits), or None.

    Stricter than ``int()``: ``1_0``, full-width or other non-ASCII digits, spaces inside and
    over-long numbers are not integers in the board's files (the board software writes none).
    """
    text = text.strip(" \t")
    return int(text) if _BOARD_INT.fullmatch(text) else None


def write_atomic(files: dict[Path, bytes]) -> list[Path]:
    """Write every ``path → data`` or none, with the user's umask (engine.fileio)."""
    return write_atomic_files({Path(p): d for p, d in files.items()}, FormatError)


def read_guarded(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of ``path``, refusing missing, non-regular or oversized files with FormatError."""
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise FormatError(f"{path}: file not found") from None
    except OSError as e:
        raise FormatError(f"{path}: cannot read: {e}") from None
    if not path.is_file():
        raise FormatError(f"{path}: not a regular file")
    if size > max_bytes:
        raise FormatError(
            f"{path}: file is {size} bytes, more than a board file can be ({max_bytes})"
        )
    try:
        return path.read_bytes()
    except OSError as e:
        raise FormatError(f"{path}: cannot read: {e}") from None


def decode_text(data: bytes, path: str | Path, encoding: str) -> str:
    """``data`` decoded as ``encoding``; binary content raises FormatError with the offset."""
    nul = data.find(b"\x00")
    if nul >= 0:
        raise FormatError(f"{path}: byte {nul}: NUL byte, not a text file")
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise FormatError(
            f"{path}: line {line}: byte {e.start} (0x{data[e.start]:02x}) is not {encoding} text"
        ) from None
