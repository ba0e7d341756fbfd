"""Safe file access for the board formats: atomic writes and guarded reads."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from engine.errors import FormatError

MAX_FILE_BYTES = 1 << 20  # 1 MiB: far above any 100-pose board file


def write_atomic(files: dict[Path, bytes]) -> list[Path]:
    """Write every ``path → data`` or none: temporaries first, then one rename per file.

    An existing file is replaced only once all the new contents are on disk; on any failure the
    temporaries are removed and every existing file is left as it was.
    """
    temps: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            if not path.parent.is_dir():
                raise FormatError(f"{path}: directory {path.parent} does not exist")
            mode = path.stat().st_mode & 0o777 if path.is_file() else 0o644
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            temps.append((Path(tmp), path))
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, mode)
        for tmp, path in temps:
            os.replace(tmp, path)
    except OSError as e:
        raise FormatError(f"could not write {', '.join(str(p) for p in files)}: {e}") from e
    finally:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
    return [Path(p) for p in files]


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
