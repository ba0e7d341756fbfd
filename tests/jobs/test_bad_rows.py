"""Jobs survive bad rows and bad store files: a row that cannot be read fails alone, with its
reason; an empty or foreign store file is refused until `gaitstudio jobs init` replaces it."""

from __future__ import annotations

import dataclasses
import json
import signal
import sqlite3
import subprocess
import sys
import time

from engine.jobs import JobState, JobStore
from tests.jobs.procs import TINY, arm_motion, gaitstudio, start_worker, wait_for, worker_logs


def _corrupt(tmp_path, job_id: int, column: str, value: str) -> None:
    with sqlite3.connect(tmp_path / "jobs.sqlite3") as db:
        db.execute(f"UPDATE jobs SET {column} = ? WHERE id = ?", (value, job_id))
    db.close()


def test_a_corrupted_row_fails_alone_and_the_worker_runs_the_healthy_job(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        bad_settings = store.submit(arm_motion(robot), TINY).id
        bad_motion = store.submit(arm_motion(robot), TINY).id
        healthy = store.submit(arm_motion(robot), TINY).id
    _corrupt(tmp_path, bad_settings, "settings", "{not json")
    _corrupt(tmp_path, bad_motion, "motion", '{"robot": "khr1-21", "keyframes": 3}')

    listed = gaitstudio(tmp_path, "jobs", "list", "--json")  # before any worker: shown as failed
    assert listed.returncode == 0 and "Traceback" not in listed.stderr, listed.stderr
    by_id = {j["id"]: j for j in json.loads(listed.stdout)}
    assert by_id[bad_settings]["state"] == "failed"
    assert "settings column is not JSON" in by_id[bad_settings]["error"]
    table = gaitstudio(tmp_path, "jobs", "list")
    assert table.returncode == 0 and "Traceback" not in table.stderr, table.stderr
    shown = gaitstudio(tmp_path, "jobs", "show", str(bad_settings))
    assert shown.returncode == 0, shown.stderr
    assert "failed" in shown.stdout and "unreadable job row" in shown.stdout
    result = gaitstudio(tmp_path, "jobs", "result", str(bad_settings), "-o", str(tmp_path / "o"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "not succeeded" in result.stderr and "unreadable job row" in result.stderr

    worker = start_worker(tmp_path, "--exit-when-idle")
    assert worker.wait(180) == 0, worker_logs(tmp_path)
    with JobStore.open(tmp_path) as store:
        assert store.get(healthy).state == JobState.SUCCEEDED, worker_logs(tmp_path)
        for job_id, why in ((bad_settings, "settings column is not JSON"),
                            (bad_motion, "motion is unreadable")):  # fmt: skip
            job = store.get(job_id)
            assert job.state == JobState.FAILED and why in job.error, job.error
            assert [e.kind for e in store.events(job_id=job_id)][-1] == "failed"
            assert job.attempts <= 1  # failed once, never retried
    with sqlite3.connect(tmp_path / "jobs.sqlite3") as db:  # marked failed in the row itself
        states = dict(db.execute("SELECT id, state FROM jobs").fetchall())
    db.close()
    assert states == {bad_settings: "failed", bad_motion: "failed", healthy: "succeeded"}


def test_an_empty_store_file_is_refused_until_jobs_init(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        store.submit(arm_motion(robot), TINY)
    path = tmp_path / "jobs.sqlite3"
    path.write_bytes(b"")  # e.g. truncated by a full disk or a bad copy
    for args in (("jobs", "list"), ("jobs", "show", "1"), ("worker", "--exit-when-idle")):
        out = gaitstudio(tmp_path, *args)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
        assert "empty (0 bytes)" in out.stderr and "gaitstudio jobs init" in out.stderr
        assert path.stat().st_size == 0  # never silently re-initialised
    out = gaitstudio(tmp_path, "jobs", "init")
    assert out.returncode == 0 and "moved it to" in out.stdout, out.stderr
    aside = list(tmp_path.glob("jobs.sqlite3.unusable-*"))
    assert len(aside) == 1 and aside[0].stat().st_size == 0  # kept, not deleted
    listed = gaitstudio(tmp_path, "jobs", "list", "--json")
    assert listed.returncode == 0 and json.loads(listed.stdout) == []
    again = gaitstudio(tmp_path, "jobs", "init")  # a usable store is left alone
    assert again.returncode == 0 and "nothing changed" in again.stdout


def test_a_foreign_sqlite_file_is_refused_until_jobs_init(tmp_path):
    path = tmp_path / "jobs.sqlite3"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE photos (id INTEGER PRIMARY KEY, data BLOB)")
        db.execute("INSERT INTO photos (data) VALUES (x'00ff')")
    db.close()
    before = path.read_bytes()
    out = gaitstudio(tmp_path, "jobs", "list")
    assert out.returncode == 2 and "another application" in out.stderr, out.stderr
    assert path.read_bytes() == before
    out = gaitstudio(tmp_path, "jobs", "init")
    assert out.returncode == 0 and "moved it to" in out.stdout
    (aside,) = tmp_path.glob("jobs.sqlite3.unusable-*")
    assert aside.read_bytes() == before
    with JobStore.open(tmp_path) as store:
        assert store.list() == []


def test_a_worker_whose_store_breaks_under_it_exits_non_zero(tmp_path, robot):
    with JobStore.open(tmp_path):
        pass
    worker = start_worker(tmp_path)  # idle, polling
    wait_for(lambda: "slot(s)" in worker_logs(tmp_path), 60, "the worker to start")
    with sqlite3.connect(tmp_path / "jobs.sqlite3") as db:  # the store loses its events table
        db.execute("DROP TABLE events")
    db.close()
    with sqlite3.connect(tmp_path / "jobs.sqlite3") as db:
        db.execute(
            "INSERT INTO jobs (robot, state, motion, settings, max_attempts, created_at)"
            " VALUES ('khr1-21', 'queued', '{}', '{}', 1, ?)",
            (time.time(),),
        )
    db.close()
    assert worker.wait(60) == 1, worker_logs(tmp_path)
    assert "failed" in worker_logs(tmp_path) and "events" in worker_logs(tmp_path)


def test_result_keeps_meta_and_removes_the_temporary_of_a_killed_writer(tmp_path, robot):
    out_file = tmp_path / "out.json"
    meta = {"author": "ana", "notes": ["first try"]}
    motion = dataclasses.replace(arm_motion(robot), meta=meta)
    with JobStore.open(tmp_path) as store:
        job = store.submit(motion, {**TINY, "max_iter": 1})
        assert store.get(job.id).motion.meta == meta
    worker = start_worker(tmp_path, "--exit-when-idle")
    assert worker.wait(120) == 0, worker_logs(tmp_path)
    # a writer killed half-way through: its temporary beside the target stays behind
    code = (
        "import os, sys, time\n"
        "p = os.path.join(sys.argv[1], f'.out.json.{os.getpid()}.x1.tmp')\n"
        "open(p, 'w').write('{\"half')\n"
        "print(p, flush=True)\n"
        "time.sleep(60)\n"
    )
    writer = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE)
    tmp = writer.stdout.readline().decode().strip()
    writer.send_signal(signal.SIGKILL)
    writer.wait()
    assert (tmp_path / tmp).exists()
    out = gaitstudio(tmp_path, "jobs", "result", str(job.id), "-o", str(out_file))
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / tmp).exists() and list(tmp_path.glob(".out.json.*")) == []
    written = json.loads(out_file.read_text())
    assert written["format"] == "gaitstudio-motion" and written["meta"] == meta
