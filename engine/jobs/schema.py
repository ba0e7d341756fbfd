"""The job store's schema: versioned migrations, and opening a file only if it is ours.

The file is stamped with ``PRAGMA application_id`` (``GAIT``) and ``PRAGMA user_version`` (the
schema version). Opening checks the 100-byte SQLite header before SQLite touches the file, then
the stamp and the tables, and only then writes (WAL mode, pending migrations). A file that is not
SQLite, is corrupted, belongs to another program or to a newer gaitstudio is refused with a
:class:`~engine.errors.JobError` and left byte-for-byte untouched.
"""

from __future__ import annotations

import logging
import os
import sqlite3
import threading
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from engine.errors import JobError

log = logging.getLogger(__name__)

APPLICATION_ID = 0x47414954  # b"GAIT"
SQLITE_MAGIC = b"SQLite format 3\x00"
BUSY_TIMEOUT_MS = 30_000

# Migration N (1-based) brings a version N-1 file to version N. Append only; never edit one.
MIGRATIONS: tuple[str, ...] = (
    """
    CREATE TABLE jobs (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL DEFAULT '',
        robot TEXT NOT NULL,
        state TEXT NOT NULL
            CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
        priority INTEGER NOT NULL DEFAULT 0,
        motion TEXT NOT NULL,
        settings TEXT NOT NULL,
        attempts INTEGER NOT NULL DEFAULT 0,
        max_attempts INTEGER NOT NULL CHECK (max_attempts >= 1),
        worker TEXT,
        heartbeat_at REAL,
        cancel_requested INTEGER NOT NULL DEFAULT 0,
        created_at REAL NOT NULL,
        started_at REAL,
        finished_at REAL,
        best_motion TEXT,
        best_chi REAL,
        result TEXT,
        error TEXT
    );
    CREATE INDEX jobs_queue ON jobs (state, priority DESC, id);
    CREATE TABLE iterations (
        job_id INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
        iteration INTEGER NOT NULL,
        attempt INTEGER NOT NULL,
        chi REAL NOT NULL,
        grad_norm REAL,
        step REAL,
        simulations INTEGER NOT NULL,
        wall_time REAL NOT NULL,
        fell INTEGER NOT NULL,
        at REAL NOT NULL,
        PRIMARY KEY (job_id, iteration)
    );
    CREATE TABLE events (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        job_id INTEGER NOT NULL,
        kind TEXT NOT NULL,
        at REAL NOT NULL,
        data TEXT NOT NULL DEFAULT '{}'
    );
    CREATE INDEX events_by_job ON events (job_id, id);
    """,
    # 2: the optimiser's state after the latest iteration (engine.enhance.state), for resume
    """
    ALTER TABLE jobs ADD COLUMN checkpoint TEXT
    """,
)
TABLES = frozenset({"jobs", "iterations", "events"})


# Store files this process holds open, by real path. The raw header check must not run while
# one is open: closing *any* descriptor of a file drops all of this process's POSIX locks on it,
# so SQLite's WAL presence lock would vanish and another process could reset the WAL under us.
_OPEN: Counter[str] = Counter()
_OPEN_LOCK = threading.Lock()


def open_store_db(path: Path, migrations: Sequence[str] = MIGRATIONS) -> sqlite3.Connection:
    """Open the job store at ``path`` (created if there is no file), migrated to
    ``len(migrations)``; pair with :func:`close_store_db`. An empty or foreign file is refused
    (see :func:`init_store` to replace one)."""
    with _OPEN_LOCK:
        key = os.path.realpath(path)
        checked = _OPEN[key] > 0
        if not checked and not path.exists():
            _create(path, migrations)
        conn = _open(path, migrations, checked=checked)
        _OPEN[key] += 1
    return conn


def close_store_db(conn: sqlite3.Connection, path: Path) -> None:
    """Close a connection made by :func:`open_store_db`."""
    with _OPEN_LOCK:
        conn.close()
        key = os.path.realpath(path)
        _OPEN[key] -= 1
        if _OPEN[key] <= 0:
            del _OPEN[key]


def init_store(path: Path, migrations: Sequence[str] = MIGRATIONS) -> str:
    """Make ``path`` a usable job store: create it if absent, keep it if it is one, else move
    the unusable file aside (``NAME.unusable-TIME``, never deleted) and create a fresh one.

    Returns a sentence saying which of these happened.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise JobError(f"{path}: directory {path.parent} does not exist")
    with _OPEN_LOCK:
        if _OPEN[os.path.realpath(path)] > 0:
            return f"{path}: already a job store (open in this process); nothing changed"
        if not path.exists():
            _create(path, migrations)
            return f"{path}: created a new, empty job store"
        try:
            close_conn = _open(path, migrations, checked=False)
        except JobError as e:
            reason = str(e)
        else:
            close_conn.close()
            return f"{path}: already a usable job store; nothing changed"
        aside = path.with_name(f"{path.name}.unusable-{time.strftime('%Y%m%dT%H%M%S')}")
        for suffix in ("", "-wal", "-shm"):
            src = Path(str(path) + suffix)
            if src.exists():
                os.replace(src, Path(str(aside) + suffix))
        _create(path, migrations)
        log.warning("job store %s replaced; the old file is %s (%s)", path, aside, reason)
        return (
            f"{path}: was not a usable job store ({reason}); moved it to {aside}, created a new one"
        )


def _create(path: Path, migrations: Sequence[str]) -> None:
    """Create a migrated, WAL-mode store at ``path`` whole: built under a temporary name and
    linked into place, so no process ever sees a half-made (empty) store file. If another
    process created ``path`` meanwhile, its file is kept."""
    if not path.parent.is_dir():
        raise JobError(
            f"{path}: cannot create the job store: directory {path.parent} does not exist"
        )
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.new")
    try:
        for suffix in ("", "-wal", "-shm"):  # a leftover of a killed process with our pid
            Path(str(tmp) + suffix).unlink(missing_ok=True)
        conn = sqlite3.connect(tmp, isolation_level=None)
        try:
            conn.execute("PRAGMA journal_mode = WAL")
            migrate(conn, migrations)
        finally:
            conn.close()
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # someone else's store won the race; use theirs
    except (OSError, sqlite3.Error) as e:
        raise JobError(f"{path}: cannot create the job store: {e}") from e
    finally:
        for suffix in ("", "-wal", "-shm"):
            Path(str(tmp) + suffix).unlink(missing_ok=True)


def _open(path: Path, migrations: Sequence[str], checked: bool) -> sqlite3.Connection:
    if not checked:
        _check_header(path, len(migrations))
    try:
        conn = sqlite3.connect(
            path, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None, check_same_thread=False
        )
    except sqlite3.Error as e:
        raise JobError(f"{path}: cannot open the job store: {e}") from e
    try:
        if not checked:
            _check_contents(conn, path, len(migrations))
        conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("PRAGMA synchronous = NORMAL")
        conn.execute("PRAGMA foreign_keys = ON")
        migrate(conn, migrations)
    except sqlite3.DatabaseError as e:
        conn.close()
        raise JobError(f"{path}: not a usable job store ({e}); the file was left untouched") from e
    except JobError:
        conn.close()
        raise
    conn.row_factory = sqlite3.Row
    return conn


def migrate(conn: sqlite3.Connection, migrations: Sequence[str] = MIGRATIONS) -> int:
    """Apply the pending migrations, each in its own transaction; returns the final version."""
    version = conn.execute("PRAGMA user_version").fetchall()[0][0]
    for n in range(version + 1, len(migrations) + 1):
        log.info("job store: migrating schema %d -> %d", n - 1, n)
        conn.execute("BEGIN IMMEDIATE")
        try:
            current = conn.execute("PRAGMA user_version").fetchall()[0][0]
            if current >= n:  # another process migrated meanwhile
                conn.execute("ROLLBACK")
                continue
            for statement in _statements(migrations[n - 1]):
                conn.execute(statement)
            conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            conn.execute(f"PRAGMA user_version = {n}")
            conn.execute("COMMIT")
        except BaseException:
            conn.execute("ROLLBACK")
            raise
    return conn.execute("PRAGMA user_version").fetchall()[0][0]


def _statements(script: str) -> list[str]:
    """Split a migration script into statements (no semicolons inside our statements)."""
    return [s.strip() for s in script.split(";") if s.strip()]


def _check_header(path: Path, latest: int) -> None:
    """Refuse a file whose raw SQLite header is not a gaitstudio job store we can read."""
    try:
        with path.open("rb") as f:
            header = f.read(100)
    except OSError as e:
        raise JobError(f"{path}: cannot read the job store: {e.strerror}") from e
    if not header:
        raise JobError(
            f"{path}: the job store file is empty (0 bytes); refusing to use it, the jobs it "
            "held may be elsewhere (a backup); `gaitstudio jobs init` moves it aside and starts "
            "a new store"
        )
    if len(header) < 100 or not header.startswith(SQLITE_MAGIC):
        raise JobError(
            f"{path}: not an SQLite database (corrupted or another kind of file); "
            "refusing to use it as the job store; the file was left untouched "
            "(`gaitstudio jobs init` moves it aside and starts a new store)"
        )
    user_version = int.from_bytes(header[60:64], "big")
    application_id = int.from_bytes(header[68:72], "big")
    if application_id not in (0, APPLICATION_ID):
        raise JobError(
            f"{path}: an SQLite database of another application (application_id "
            f"{application_id:#010x}), not a gaitstudio job store; the file was left untouched"
        )
    if application_id == APPLICATION_ID and user_version > latest:
        raise JobError(
            f"{path}: job store schema version {user_version} is newer than this gaitstudio "
            f"understands ({latest}); upgrade gaitstudio; the file was left untouched"
        )


def _check_contents(conn: sqlite3.Connection, path: Path, latest: int) -> None:
    """Refuse a readable SQLite file that is not (or no longer) a consistent job store.

    (The raw header can lag behind in WAL mode until a checkpoint: the stamp is read again here.)
    """
    app_id = conn.execute("PRAGMA application_id").fetchall()[0][0]
    version = conn.execute("PRAGMA user_version").fetchall()[0][0]
    if app_id == APPLICATION_ID and version > latest:
        raise JobError(
            f"{path}: job store schema version {version} is newer than this gaitstudio "
            f"understands ({latest}); upgrade gaitstudio; the file was left untouched"
        )
    if app_id not in (0, APPLICATION_ID):
        raise JobError(
            f"{path}: an SQLite database of another application (application_id "
            f"{app_id:#010x}), not a gaitstudio job store; the file was left untouched"
        )
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    tables.discard("sqlite_sequence")
    if app_id == 0 and tables:
        raise JobError(
            f"{path}: an SQLite database of another application (tables {sorted(tables)}), "
            "not a gaitstudio job store; the file was left untouched"
        )
    if app_id == APPLICATION_ID and not TABLES <= tables:
        raise JobError(
            f"{path}: job store is missing tables {sorted(TABLES - tables)}; "
            "the file was left untouched"
        )
    check = conn.execute("PRAGMA quick_check").fetchall()[0][0]
    if check != "ok":
        raise JobError(f"{path}: job store is corrupted ({check}); the file was left untouched")
