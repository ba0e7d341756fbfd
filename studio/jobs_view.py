"""The studio's view of the job store: jobs, their χ histories, kept current from the events.

The store's rows are read once when the studio starts; after that the event stream (a background
subscription with its own connection) appends iterations and refreshes a job on every state
change. The histories held here are exactly the store's rows (same iteration numbers, same χ), so
a tab opened mid-job is shown the full history so far. A history row is a typed
:class:`HistoryPoint`, made in one place (:func:`history_point`) from the store's record or an
iteration event. The view also holds which job the studio shows (shared by every tab).
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from engine.jobs import IterationRecord, JobEvent, JobStore, subscribe
from engine.jobs.records import Job
from engine.jobs.submission import prepare_program
from engine.motion import Motion
from engine.program import MotionDocument

log = logging.getLogger(__name__)

STATE_KINDS = frozenset(
    {"submitted", "started", "requeued", "cancel_requested", "succeeded", "failed", "cancelled"}
)


@dataclass(frozen=True)
class HistoryPoint:
    """One iteration of a job as the studio shows it: χ (None: not finite, a fall), ‖∇χ‖ (None
    at iteration 0), the simulations and wall time [s] so far in its attempt."""

    iteration: int
    attempt: int
    chi: float | None
    grad_norm: float | None
    simulations: int
    wall_time: float

    @property
    def sims_per_s(self) -> float:
        """Simulations per second of wall time in its attempt (0 before any time passed)."""
        return self.simulations / self.wall_time if self.wall_time else 0.0


def history_point(row: IterationRecord | Mapping[str, Any]) -> HistoryPoint:
    """The one adapter from the jobs' iteration values: a stored record, or an iteration event's
    data (the record's JSON form, ``IterationRecord.to_dict()``)."""
    d = row.to_dict() if isinstance(row, IterationRecord) else row
    return HistoryPoint(
        iteration=int(d["iteration"]),
        attempt=int(d["attempt"]),
        chi=None if d["chi"] is None else float(d["chi"]),
        grad_norm=None if d["grad_norm"] is None else float(d["grad_norm"]),
        simulations=int(d["simulations"]),
        wall_time=float(d["wall_time"]),
    )


@dataclass
class JobRecord:
    """One job as the studio knows it: the stored job and its χ history."""

    job: Job
    history: list[HistoryPoint] = field(default_factory=list)
    requeued: int = 0  # how many times a worker died under it (seen in the events)

    def add_iteration(self, point: HistoryPoint) -> None:
        """Add (or replace, when a resumed attempt repeats a number) one history point."""
        self.history = [h for h in self.history if h.iteration < point.iteration] + [point]


class JobsView:
    """Jobs of the store in ``data_dir``, kept current; every listener (``on_change`` and those
    subscribed) is called with the job id after each event and after ``select``."""

    def __init__(
        self,
        data_dir: str | os.PathLike | None,
        on_change: Callable[[int], None] | None = None,
    ) -> None:
        self.store = JobStore.open(data_dir)
        self.robot: Any = None  # the studio's robot model (its overlay and --set go with jobs)
        self._listeners: list[Callable[[int], None]] = [on_change] if on_change else []
        self._lock = threading.Lock()
        cursor = self.store.last_event_id()
        self._jobs: dict[int, JobRecord] = {}
        for job in self.store.list(limit=50):
            points = [history_point(h) for h in self.store.history(job.id)]
            self._jobs[job.id] = JobRecord(job, points)
        self._selected = max(self._jobs, default=None)  # the newest job is shown first
        self._sub = subscribe(None, self._event, cursor=cursor, store_path=self.store.path)

    def subscribe(self, listener: Callable[[int], None]) -> None:
        """Call ``listener(job_id)`` after every change of a job (from the events' thread)."""
        self._listeners.append(listener)

    @property
    def selected(self) -> int | None:
        """The id of the job the studio shows (None while there is none)."""
        return self._selected

    def select(self, job_id: int) -> None:
        """Show job ``job_id`` (in every panel and tab)."""
        with self._lock:
            self._selected = job_id
        self._changed(job_id)

    def submit(
        self,
        motion: Motion | MotionDocument,
        settings: dict[str, Any],
        name: str = "",
        **board: Any,
    ) -> Job:
        """Check and queue the making of a board program of ``motion`` (a document: its drawn
        motion, warm-started from its program if it has one) with the defaults of
        ``gaitstudio enhance`` under ``settings`` (``board``: board_format, profile, parts,
        export_aware, as its flags); raises the reason it cannot be queued. The finished job's
        document (drawn motion + program): ``view.store.get(job_id).document(robot)``."""
        doc, full = prepare_program(motion, settings, self.robot, **board)
        job = self.store.submit(doc, full, name=name or doc.drawn.name)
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
        self._changed(event.job_id)

    def _changed(self, job_id: int) -> None:
        for listener in list(self._listeners):
            listener(job_id)

    def _apply(self, event: JobEvent) -> None:
        if event.kind == "iteration":
            point = history_point(event.data)
            with self._lock:
                rec = self._jobs.get(event.job_id)
            if rec is None:
                rec = JobRecord(self.store.get(event.job_id))
            with self._lock:
                rec = self._jobs.setdefault(event.job_id, rec)
                rec.add_iteration(point)
            return
        if event.kind in STATE_KINDS:
            job = self.store.get(event.job_id)
            with self._lock:
                rec = self._jobs.setdefault(event.job_id, JobRecord(job))
                rec.job = job
                if event.kind == "requeued":
                    rec.requeued += 1
