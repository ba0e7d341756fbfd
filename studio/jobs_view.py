"""The studio's view of the job store: jobs, their χ histories, kept current from the events.

The store's rows are read once when the studio starts; after that the event stream (a background
subscription with its own connection) appends iterations and refreshes a job on every state
change. The histories held here are exactly the store's rows (same iteration numbers, same χ), so
a tab opened mid-job is shown the full history so far.
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from engine.jobs import JobEvent, JobStore, subscribe
from engine.jobs.model import Job
from engine.motion import Motion

log = logging.getLogger(__name__)

STATE_KINDS = frozenset(
    {"submitted", "started", "requeued", "cancel_requested", "succeeded", "failed", "cancelled"}
)


@dataclass
class JobRecord:
    """One job as the studio knows it: the stored job and its χ history rows (dicts)."""

    job: Job
    history: list[dict[str, Any]] = field(default_factory=list)
    requeued: int = 0  # how many times a worker died under it (seen in the events)

    def add_iteration(self, row: dict[str, Any]) -> None:
        """Add (or replace, when a resumed attempt repeats a number) one history row."""
        n = int(row["iteration"])
        self.history = [h for h in self.history if int(h["iteration"]) < n] + [row]


class JobsView:
    """Jobs of the store in ``data_dir``, kept current; ``on_change(job_id)`` after each event."""

    def __init__(
        self, data_dir: str | os.PathLike | None, on_change: Callable[[int], None]
    ) -> None:
        self.store = JobStore.open(data_dir)
        self.robot: Any = None  # the studio's robot model (its overlay and --set go with jobs)
        self._on_change = on_change
        self._lock = threading.Lock()
        cursor = self.store.last_event_id()
        self._jobs: dict[int, JobRecord] = {}
        for job in self.store.list(limit=50):
            rows = [h.to_dict() for h in self.store.history(job.id)]
            self._jobs[job.id] = JobRecord(job, rows)
        self._sub = subscribe(None, self._event, cursor=cursor, store_path=self.store.path)

    def submit(self, motion: Motion, settings: dict[str, Any], name: str = "") -> Job:
        """Check and queue an enhancement of ``motion``; raises the reason it cannot be queued."""
        from engine.jobs.submission import prepare

        motion, full = prepare(motion, settings, self.robot)
        job = self.store.submit(motion, full, name=name)
        with self._lock:
            self._jobs.setdefault(job.id, JobRecord(job))
        return job

    def cancel(self, job_id: int) -> None:
        """Cancel a queued job, or ask its worker to stop a running one."""
        self.store.cancel(job_id)

    def ids(self) -> list[int]:
        """Known job ids, newest first."""
        with self._lock:
            return sorted(self._jobs, reverse=True)

    def record(self, job_id: int) -> JobRecord | None:
        """A copy of what is known of job ``job_id`` (None if unknown)."""
        with self._lock:
            r = self._jobs.get(job_id)
            return None if r is None else JobRecord(r.job, list(r.history), r.requeued)

    def close(self) -> None:
        """Stop following the events and close the store."""
        self._sub.stop()
        self.store.close()

    def _event(self, event: JobEvent) -> None:
        try:
            self._apply(event)
        except Exception:  # one bad event must not end the subscription; logged with traceback
            log.exception("job event %s not applied", event.id)
            return
        self._on_change(event.job_id)

    def _apply(self, event: JobEvent) -> None:
        if event.kind == "iteration":
            row = {k: v for k, v in event.data.items() if k != "motion"}
            with self._lock:
                rec = self._jobs.get(event.job_id)
            if rec is None:
                rec = JobRecord(self.store.get(event.job_id))
            with self._lock:
                rec = self._jobs.setdefault(event.job_id, rec)
                rec.add_iteration(row)
            return
        if event.kind in STATE_KINDS:
            job = self.store.get(event.job_id)
            with self._lock:
                rec = self._jobs.setdefault(event.job_id, JobRecord(job))
                rec.job = job
                if event.kind == "requeued":
                    rec.requeued += 1
