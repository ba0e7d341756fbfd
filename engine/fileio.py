"""The one atomic file writer: a file is replaced whole or not at all, with the user's umask.

Every writer of the product (motions, board files, reports, job results, autosaves) goes
through :func:`write_atomic` or :func:`write_atomic_files`. Temporaries are named
``.<name>.<pid>.<random>.tmp`` beside the target; those left by a writer that was killed (its
process no longer exists) are removed by the next write of the same target.
"""

from __future__ import annotations

import logging
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

from engine.errors import StudioError

log = logging.getLogger(__name__)


def _umask_mode() -> int:
    """The mode a new file gets from the process's umask (0o666 & ~umask)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _pid_alive(pid: int) -> bool:
    """Whether a process with this id exists (on this machine)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporaries of ``path`` whose writing process is gone; returns those removed."""
    removed = []
    if not path.parent.is_dir():
        return removed
    prefix = f".{path.name}."
    for tmp in path.parent.iterdir():
        name = tmp.name
        if not (name.startswith(prefix) and name.endswith(".tmp")):
            continue
        pid_text = name[len(prefix) :].split(".", 1)[0]
        if not pid_text.isdigit() or _pid_alive(int(pid_text)):
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
        except OSError:
            pass
    if removed:
        log.info("removed %d temporary file(s) of an interrupted write of %s", len(removed), path)
    return removed


def write_atomic_files(
    files: Mapping[Path, bytes | str], error: type[StudioError] = StudioError
) -> list[Path]:
    """Write every ``path → data`` or none (str is written as UTF-8); raises ``error`` on failure.

    Temporaries come first, then one rename per file: an existing file is replaced only once all
    the new contents are on disk, and on any failure every existing file is left as it was. A
    replaced file keeps its mode; a new one gets 0o666 less the umask.
    """
    temps: list[tuple[Path, Path]] = []
    targets = [Path(p) for p in files]
    try:
        for path, data in zip(targets, files.values(), strict=True):
            if not path.parent.is_dir():
                raise error(f"{path}: could not write: directory {path.parent} does not exist")
            remove_stale_temporaries(path)
            mode = path.stat().st_mode & 0o777 if path.is_file() else _umask_mode()
            fd, tmp = tempfile.mkstemp(
                prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent
            )
            temps.append((Path(tmp), path))
            raw = data.encode("utf-8") if isinstance(data, str) else data
            with os.fdopen(fd, "wb") as f:
                f.write(raw)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, mode)
        for tmp, path in temps:
            os.replace(tmp, path)
    except OSError as e:
        raise error(f"{', '.join(str(p) for p in targets)}: could not write: {e}") from e
    finally:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
    return targets


def write_atomic(
    path: str | os.PathLike, data: bytes | str, error: type[StudioError] = StudioError
) -> Path:
    """Write ``data`` to ``path`` whole or not at all; raises ``error`` naming the path."""
    return write_atomic_files({Path(path): data}, error)[0]
