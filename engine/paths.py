"""The data directory: where the job store and autosaves live."""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs

from engine.errors import JobError

ENV_VAR = "GAITSTUDIO_DATA"
APP_NAME = "gaitstudio"


def data_dir(explicit: str | os.PathLike | None = None, *, create: bool = True) -> Path:
    """The data directory: ``explicit`` (``--data-dir``), else ``$GAITSTUDIO_DATA``, else the
    user's data directory (platformdirs); created if missing unless ``create`` is False."""
    raw = explicit if explicit not in (None, "") else os.environ.get(ENV_VAR) or None
    path = Path(raw).expanduser() if raw else Path(platformdirs.user_data_dir(APP_NAME))
    if path.exists() and not path.is_dir():
        raise JobError(f"data directory {path} exists and is not a directory")
    if create:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise JobError(f"data directory {path} cannot be created: {e.strerror}") from e
    return path


def job_store_path(directory: str | os.PathLike | None = None) -> Path:
    """The job store's SQLite file inside the data directory."""
    return data_dir(directory) / "jobs.sqlite3"
