"""Opening the store: fresh files are stamped and migrated; anything else is refused untouched."""

from __future__ import annotations

import sqlite3

import pytest

from engine.errors import JobError
from engine.jobs import JobState, JobStore
from engine.jobs.schema import APPLICATION_ID, MIGRATIONS
from tests.jobs.conftest import same_motion


def test_fresh_store_is_stamped_wal_and_at_latest_version(tmp_path):
    JobStore(tmp_path / "j.db").close()
    conn = sqlite3.connect(tmp_path / "j.db")
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert conn.execute("PRAGMA user_version").fetchone()[0] == len(MIGRATIONS)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def _refused_untouched(path, match):
    before = path.read_bytes()
    with pytest.raises(JobError, match=match) as info:
        JobStore(path)
    assert path.read_bytes() == before
    assert "left untouched" in str(info.value)
    assert str(path) in str(info.value)


def test_random_bytes_are_refused_and_left_untouched(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    path.write_bytes(bytes(range(256)) * 40)
    _refused_untouched(path, "not an SQLite database")


def test_foreign_sqlite_database_is_refused_and_left_untouched(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL)")
    conn.execute("INSERT INTO invoices (total) VALUES (12.5)")
    conn.commit()
    conn.close()
    _refused_untouched(path, "another application")


def test_other_application_id_is_refused(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA application_id = 1234")
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()
    _refused_untouched(path, "application_id")


def test_newer_schema_is_refused(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    JobStore(path).close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA user_version = {len(MIGRATIONS) + 5}")
    conn.commit()
    conn.close()
    _refused_untouched(path, "newer than this gaitstudio")


def test_corrupted_store_is_refused_and_left_untouched(tmp_path, home_motion):
    path = tmp_path / "jobs.sqlite3"
    with JobStore(path) as s:
        for _ in range(20):
            s.submit(home_motion, {"max_iter": 2})
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.close()
    data = bytearray(path.read_bytes())
    page = int.from_bytes(data[16:18], "big")
    data[page : page + 64] = b"\xff" * 64  # garble the first page after the header page
    path.write_bytes(bytes(data))
    _refused_untouched(path, "corrupted|malformed|not a usable")


def test_migration_adds_to_an_old_store_and_keeps_its_jobs(tmp_path, home_motion):
    path = tmp_path / "jobs.sqlite3"
    with JobStore(path) as s:
        job = s.submit(home_motion, {"max_iter": 2})
    extra = "ALTER TABLE jobs ADD COLUMN tag TEXT NOT NULL DEFAULT 'x'"
    with JobStore(path, migrations=(*MIGRATIONS, extra)) as s:
        kept = s.get(job.id)
        assert kept.state == JobState.QUEUED and same_motion(kept.motion, home_motion)
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == len(MIGRATIONS) + 1
    assert conn.execute("SELECT tag FROM jobs").fetchone()[0] == "x"


def test_failed_migration_rolls_back(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    JobStore(path).close()
    bad = "CREATE TABLE extra (x); INSERT INTO no_such_table VALUES (1)"
    with pytest.raises(JobError):
        JobStore(path, migrations=(*MIGRATIONS, bad))
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == len(MIGRATIONS)
    names = {r[0] for r in conn.execute("SELECT name FROM sqlite_master")}
    assert "extra" not in names


def test_newer_schema_still_in_the_wal_is_refused(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    JobStore(path).close()
    other = sqlite3.connect(path)  # stays open: no checkpoint, the raw header still says old
    other.execute("PRAGMA wal_autocheckpoint = 0")
    other.execute(f"PRAGMA user_version = {len(MIGRATIONS) + 1}")
    other.commit()
    try:
        with pytest.raises(JobError, match="newer than this gaitstudio"):
            JobStore(path)
    finally:
        other.close()
