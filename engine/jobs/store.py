"""The job store: jobs, their χ history and their event stream in one SQLite file (WAL mode).

Every state change is one ``BEGIN IMMEDIATE`` transaction that also appends to ``events``, so a
reader following the event cursor sees exactly what the table holds. Worker-side transitions
(claim, heartbeat, iteration, finish) are fenced by a :class:`Claim`: they only apply while the row
still names the same worker and attempt, so a worker that was presumed dead and re-queued can no
longer write into the job's new attempt.
"""

from __future__ import annotations

import json
import logging
import os
import sqlite3
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from engine.enhance.result import EnhanceResult
from engine.errors import JobError
from engine.jobs.codec import document_to_json, event_data, motion_to_json, result_to_dict
from engine.jobs.faults import fault_point, write_number
from engine.jobs.records import ITERATION_COLUMNS, Claim, IterationRecord, Job, JobEvent, JobState
from engine.jobs.schema import MIGRATIONS, close_store_db, open_store_db
from engine.jobs.submission import validated_settings
from engine.motion import Motion
from engine.paths import job_store_path
from engine.program import MotionDocument

log = logging.getLogger(__name__)

DEFAULT_MAX_ATTEMPTS = 3


class JobStore:
    """One connection to the job store file; safe to share between threads (serialised)."""

    def __init__(self, path: str | os.PathLike, migrations: Sequence[str] = MIGRATIONS) -> None:
        self.path = Path(path)
        self._conn = open_store_db(self.path, migrations)
        self._lock = threading.RLock()
        self._closed = False

    @classmethod
    def open(cls, data_dir: str | os.PathLike | None = None) -> JobStore:
        """The store in ``data_dir`` (``--data-dir``, else $GAITSTUDIO_DATA, else the user's)."""
        return cls(job_store_path(data_dir))

    def close(self) -> None:
        """Close the connection."""
        with self._lock:
            if not self._closed:
                self._closed = True
                close_store_db(self._conn, self.path)

    def __enter__(self) -> JobStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _tx(self, counted: bool = True) -> Iterator[sqlite3.Connection]:
        """One write transaction (taken immediately, so concurrent writers queue, not deadlock);
        ``counted``: a sequenced job write, a fault injection point in tests."""
        with self._lock:
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                yield self._conn
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise
            n = write_number(counted)
            fault_point(n, "before")
            self._conn.execute("COMMIT")
            fault_point(n, "after")

    def _read(self, sql: str, params: Sequence[Any] = ()) -> list[sqlite3.Row]:
        with self._lock:
            return self._conn.execute(sql, params).fetchall()

    @staticmethod
    def _event(conn: sqlite3.Connection, job_id: int, kind: str, **data: Any) -> None:
        conn.execute(
            "INSERT INTO events (job_id, kind, at, data) VALUES (?, ?, ?, ?)",
            (job_id, kind, time.time(), json.dumps(data, allow_nan=False)),
        )

    # ---- submitter side ---------------------------------------------------------------------

    def submit(
        self,
        motion: Motion | MotionDocument,
        settings: dict[str, Any],
        *,
        name: str = "",
        priority: int = 0,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
    ) -> Job:
        """Queue an enhancement of ``motion`` with ``settings`` (EnhanceSettings.to_dict(), or
        some of its keys: defaults fill the rest); EnhanceError names an impossible setting.

        A MotionDocument with a program: the drawn motion is enhanced, starting from the program.
        """
        if max_attempts < 1:
            raise JobError(f"max_attempts must be at least 1, got {max_attempts}")
        settings = validated_settings(settings)
        doc = motion if isinstance(motion, MotionDocument) else MotionDocument(motion)
        motion = doc.drawn
        with self._tx() as c:
            cur = c.execute(
                "INSERT INTO jobs (name, robot, state, priority, motion, settings, max_attempts,"
                " created_at) VALUES (?, ?, 'queued', ?, ?, ?, ?, ?)",
                (
                    name or motion.name,
                    motion.robot,
                    priority,
                    document_to_json(doc),
                    json.dumps(settings, allow_nan=False),
                    max_attempts,
                    time.time(),
                ),
            )
            assert cur.lastrowid is not None  # set by the INSERT
            job_id = int(cur.lastrowid)
            self._event(c, job_id, "submitted", robot=motion.robot, name=name or motion.name)
        return self.get(job_id)

    def get(self, job_id: int) -> Job:
        """The job ``job_id``; JobError if there is none."""
        rows = self._read("SELECT * FROM jobs WHERE id = ?", (int(job_id),))
        if not rows:
            raise JobError(f"no job {job_id} in {self.path}")
        return Job.from_row(rows[0])

    def list(self, states: Sequence[str] | None = None, limit: int | None = None) -> list[Job]:
        """Jobs, newest first, optionally only those in ``states``."""
        sql, params = "SELECT * FROM jobs", []
        if states:
            sql += f" WHERE state IN ({','.join('?' * len(states))})"
            params += [str(JobState(s)) for s in states]
        sql += " ORDER BY id DESC"
        if limit is not None:
            sql += " LIMIT ?"
            params.append(int(limit))
        return [Job.from_row(r) for r in self._read(sql, params)]

    def history(self, job_id: int) -> list[IterationRecord]:
        """The job's χ history, one record per iteration, in order."""
        rows = self._read(
            "SELECT * FROM iterations WHERE job_id = ? ORDER BY iteration", (int(job_id),)
        )
        return [IterationRecord.from_row(r) for r in rows]

    def cancel(self, job_id: int) -> Job:
        """Cancel a queued job at once, or ask its worker to stop a running one."""
        with self._tx() as c:
            job = self.get(job_id)
            if job.state == JobState.QUEUED:
                c.execute(
                    "UPDATE jobs SET state = 'cancelled', finished_at = ?, cancel_requested = 1,"
                    " error = 'cancelled before it started' WHERE id = ?",
                    (time.time(), job.id),
                )
                self._event(c, job.id, "cancelled", before_start=True)
            elif job.state == JobState.RUNNING:
                if not job.cancel_requested:
                    c.execute("UPDATE jobs SET cancel_requested = 1 WHERE id = ?", (job.id,))
                    self._event(c, job.id, "cancel_requested", worker=job.worker)
            else:
                raise JobError(f"job {job.id} already {job.state}; nothing to cancel")
        return self.get(job_id)

    # ---- event stream -----------------------------------------------------------------------

    def events(
        self, cursor: int = 0, job_id: int | None = None, limit: int = 1000
    ) -> list[JobEvent]:
        """Events with id > ``cursor`` (all jobs, or one), oldest first, at most ``limit``."""
        if job_id is None:
            sql = "SELECT * FROM events WHERE id > ? ORDER BY id LIMIT ?"
            params: tuple = (int(cursor), int(limit))
        else:
            sql = "SELECT * FROM events WHERE job_id = ? AND id > ? ORDER BY id LIMIT ?"
            params = (int(job_id), int(cursor), int(limit))
        return [
            JobEvent(r["id"], r["job_id"], r["kind"], r["at"], event_data(r["data"]))
            for r in self._read(sql, params)
        ]

    def change_token(self) -> tuple[int, int]:
        """Changes whenever any connection commits (``PRAGMA data_version`` for the others',
        ``total_changes`` for this one's): a change check that reads no table."""
        with self._lock:
            version = self._conn.execute("PRAGMA data_version").fetchall()[0][0]
            return int(version), self._conn.total_changes

    def last_event_id(self) -> int:
        """The newest event's id (0 if none): a cursor that skips the past."""
        return int(self._read("SELECT COALESCE(MAX(id), 0) FROM events")[0][0])

    def note(self, job_id: int, kind: str, **data: Any) -> None:
        """Append an informational event (e.g. 'resumed') to a job's stream."""
        with self._tx() as c:
            self._event(c, int(job_id), kind, **data)

    # ---- worker side ------------------------------------------------------------------------

    def claim(self, worker: str) -> tuple[Job, Claim] | None:
        """Atomically take the next queued job (highest priority, then oldest) for ``worker``.

        A queued row that cannot be read is marked failed with the reason on the way (it would
        fail every worker that took it) and the next one is taken.
        """
        while True:
            if not self._read("SELECT 1 FROM jobs WHERE state = 'queued' LIMIT 1"):
                return None  # idle pollers only read: no write lock taken while queue is empty
            with self._tx() as c:
                rows = c.execute(
                    "SELECT id FROM jobs WHERE state = 'queued' ORDER BY priority DESC, id LIMIT 1"
                ).fetchall()  # fetchall: a half-read statement would pin an old read snapshot
                if not rows:
                    return None
                job_id = rows[0]["id"]
                bad = Job.from_row(
                    c.execute("SELECT * FROM jobs WHERE id = ?", (job_id,)).fetchall()[0]
                )
                if bad.defect is not None:
                    self._fail_unreadable(c, job_id, bad.defect, worker)
                    continue
                now = time.time()
                c.execute(
                    "UPDATE jobs SET state = 'running', worker = ?, attempts = attempts + 1,"
                    " heartbeat_at = ?, started_at = COALESCE(started_at, ?) WHERE id = ?",
                    (worker, now, now, job_id),
                )
                job = Job.from_row(
                    c.execute("SELECT * FROM jobs WHERE id = ?", (job_id,)).fetchall()[0]
                )
                self._event(c, job.id, "started", worker=worker, attempt=job.attempts)
            return job, Claim(job.id, worker, job.attempts)

    def _fail_unreadable(self, c: sqlite3.Connection, job_id: int, defect: str, by: str) -> None:
        """Mark an unreadable row failed with the reason (no other column is touched)."""
        c.execute(
            "UPDATE jobs SET state = 'failed', finished_at = ?, worker = NULL,"
            " heartbeat_at = NULL, error = ? WHERE id = ?",
            (time.time(), defect, job_id),
        )
        self._event(c, job_id, "failed", error=defect, worker=by)
        log.warning("job %d failed: %s", job_id, defect)

    @staticmethod
    def _key(claim: Claim) -> tuple[int, str, int]:
        return claim.job_id, claim.worker, claim.attempt

    _FENCE = " WHERE id = ? AND worker = ? AND attempts = ? AND state = 'running'"

    def heartbeat(self, claim: Claim) -> bool:
        """Mark the claimed job alive now; False if the claim was lost (job re-queued, etc.)."""
        with self._tx(counted=False) as c:
            cur = c.execute(
                "UPDATE jobs SET heartbeat_at = ?" + self._FENCE,
                (time.time(), claim.job_id, claim.worker, claim.attempt),
            )
        return cur.rowcount == 1

    def holds(self, claim: Claim) -> bool:
        """True while ``claim`` is still the job's current attempt."""
        rows = self._read(
            "SELECT 1 FROM jobs" + self._FENCE, (claim.job_id, claim.worker, claim.attempt)
        )
        return bool(rows)

    def cancel_requested(self, claim: Claim) -> bool:
        """True if someone asked the claimed job to stop."""
        rows = self._read("SELECT cancel_requested FROM jobs WHERE id = ?", (claim.job_id,))
        return bool(rows and rows[0][0])

    def record_iteration(
        self,
        claim: Claim,
        rec: IterationRecord,
        best_motion_json: str,
        best_chi: float,
        checkpoint_json: str | None = None,
    ) -> bool:
        """Append one iteration, the best motion so far and the optimiser's state after it (the
        job's resume point), all in one transaction; False if the claim was lost."""
        with self._tx() as c:
            cur = c.execute(
                "UPDATE jobs SET heartbeat_at = ?, best_motion = ?, best_chi = ?, checkpoint = ?"
                + self._FENCE,
                (time.time(), best_motion_json, best_chi, checkpoint_json, *self._key(claim)),
            )
            if cur.rowcount != 1:
                return False
            c.execute(
                f"INSERT INTO iterations (job_id, {', '.join(ITERATION_COLUMNS)})"
                f" VALUES (?{', ?' * len(ITERATION_COLUMNS)})",
                (claim.job_id, *rec.row()),
            )
            self._event(c, claim.job_id, "iteration", **rec.to_dict())
        return True

    def finish(
        self,
        claim: Claim,
        state: JobState,
        *,
        result: EnhanceResult | None = None,
        error: str | None = None,
    ) -> bool:
        """End the claimed job in a terminal ``state`` with the enhancer's ``result`` (over all
        attempts; its motion becomes the job's best motion); False if the claim was lost."""
        if not state.terminal:
            raise JobError(f"finish needs a terminal state, got {state}")
        summary = None if result is None else result_to_dict(result, claim.attempt)
        best_motion_json = None if result is None else motion_to_json(result.motion)
        with self._tx() as c:
            cur = c.execute(
                "UPDATE jobs SET state = ?, finished_at = ?, result = ?, error = ?,"
                " best_motion = COALESCE(?, best_motion), heartbeat_at = NULL" + self._FENCE,
                (
                    str(state),
                    time.time(),
                    None if summary is None else json.dumps(summary, allow_nan=False),
                    error,
                    best_motion_json,
                    claim.job_id,
                    claim.worker,
                    claim.attempt,
                ),
            )
            if cur.rowcount != 1:
                return False
            self._event(c, claim.job_id, str(state), error=error, result=summary)
        return True

    def release(self, claim: Claim, reason: str) -> bool:
        """Put the claimed job back in the queue without spending an attempt (worker shutdown)."""
        with self._tx() as c:
            cur = c.execute(
                "UPDATE jobs SET state = 'queued', worker = NULL, heartbeat_at = NULL,"
                " attempts = attempts - 1" + self._FENCE,
                (claim.job_id, claim.worker, claim.attempt),
            )
            if cur.rowcount == 1:
                self._event(c, claim.job_id, "requeued", reason=reason, worker=claim.worker)
        return cur.rowcount == 1

    def requeue_stale(self, stale_after: float) -> list[int]:
        """Re-queue running jobs silent for ``stale_after`` [s], or fail those out of attempts."""
        touched: list[int] = []
        cutoff = time.time() - stale_after
        if not self._read(
            "SELECT 1 FROM jobs WHERE state = 'running' AND heartbeat_at < ? LIMIT 1", (cutoff,)
        ):
            return touched
        with self._tx(counted=False) as c:
            rows = c.execute(
                "SELECT * FROM jobs WHERE state = 'running' AND heartbeat_at < ?", (cutoff,)
            ).fetchall()
            for row in rows:
                job = Job.from_row(row)
                why = (
                    f"worker {job.worker} stopped heartbeating during attempt "
                    f"{job.attempts} of {job.max_attempts}"
                )
                if job.cancel_requested:
                    c.execute(
                        "UPDATE jobs SET state = 'cancelled', finished_at = ?, error = ?"
                        " WHERE id = ?",
                        (time.time(), why + "; cancel was requested", job.id),
                    )
                    self._event(c, job.id, "cancelled", error=why)
                elif job.attempts >= job.max_attempts:
                    c.execute(
                        "UPDATE jobs SET state = 'failed', finished_at = ?, error = ? WHERE id = ?",
                        (time.time(), why + "; retry limit reached", job.id),
                    )
                    self._event(c, job.id, "failed", error=why + "; retry limit reached")
                else:
                    c.execute(
                        "UPDATE jobs SET state = 'queued', worker = NULL, heartbeat_at = NULL"
                        " WHERE id = ?",
                        (job.id,),
                    )
                    self._event(c, job.id, "requeued", reason=why, worker=job.worker)
                log.warning("job %d: %s", job.id, why)
                touched.append(job.id)
        return touched
