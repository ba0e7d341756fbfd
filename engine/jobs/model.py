"""The job store's values: a job, its iteration history rows, its events, a worker's claim."""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from engine.jobs.codec import motion_from_json
from engine.jsonsafe import finite_or_none
from engine.motion import Motion


class JobState(StrEnum):
    """Where a job is in its life: queued → running → succeeded / failed / cancelled."""

    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def terminal(self) -> bool:
        """True once the job will never run again."""
        return self in (JobState.SUCCEEDED, JobState.FAILED, JobState.CANCELLED)


@dataclass(frozen=True)
class IterationRecord:
    """One enhancer iteration of a job: χ, ‖∇χ‖ and step (None at iteration 0), simulations
    and wall time [s] so far in its attempt."""

    iteration: int
    attempt: int
    chi: float
    grad_norm: float | None
    step: float | None
    simulations: int
    wall_time: float
    fell: bool
    at: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (times [s], ``at`` is Unix time [s]; χ None if not finite: a fall)."""
        return {
            "iteration": self.iteration,
            "attempt": self.attempt,
            "chi": finite_or_none(self.chi),
            "grad_norm": self.grad_norm,
            "step": self.step,
            "simulations": self.simulations,
            "wall_time": self.wall_time,
            "fell": self.fell,
            "at": self.at,
        }

    @classmethod
    def from_row(cls, row: sqlite3.Row) -> IterationRecord:
        """From an ``iterations`` row."""
        return cls(
            iteration=row["iteration"],
            attempt=row["attempt"],
            chi=row["chi"],
            grad_norm=row["grad_norm"],
            step=row["step"],
            simulations=row["simulations"],
            wall_time=row["wall_time"],
            fell=bool(row["fell"]),
            at=row["at"],
        )


@dataclass(frozen=True, eq=False)
class Job:
    """A job as stored: input, settings (EnhanceSettings.to_dict()), state and outcome.

    Times are Unix times [s]; ``result`` is the final summary (status, χ, counts) or None.
    """

    id: int
    name: str
    robot: str
    state: JobState
    priority: int
    motion_json: str = field(repr=False)
    settings: dict[str, Any]
    attempts: int
    max_attempts: int
    worker: str | None
    heartbeat_at: float | None
    cancel_requested: bool
    created_at: float
    started_at: float | None
    finished_at: float | None
    best_motion_json: str | None = field(repr=False)
    best_chi: float | None
    result: dict[str, Any] | None
    error: str | None

    @property
    def motion(self) -> Motion:
        """The input motion."""
        return motion_from_json(self.motion_json)

    @property
    def best_motion(self) -> Motion | None:
        """The best motion found so far (the result once succeeded), or None before any."""
        return motion_from_json(self.best_motion_json) if self.best_motion_json else None

    @classmethod
    def from_row(cls, row: sqlite3.Row) -> Job:
        """From a ``jobs`` row."""
        return cls(
            id=row["id"],
            name=row["name"],
            robot=row["robot"],
            state=JobState(row["state"]),
            priority=row["priority"],
            motion_json=row["motion"],
            settings=json.loads(row["settings"]),
            attempts=row["attempts"],
            max_attempts=row["max_attempts"],
            worker=row["worker"],
            heartbeat_at=row["heartbeat_at"],
            cancel_requested=bool(row["cancel_requested"]),
            created_at=row["created_at"],
            started_at=row["started_at"],
            finished_at=row["finished_at"],
            best_motion_json=row["best_motion"],
            best_chi=row["best_chi"],
            result=json.loads(row["result"]) if row["result"] else None,
            error=row["error"],
        )

    def summary(self) -> dict[str, Any]:
        """JSON-ready dict without motions (for listings)."""
        return {
            "id": self.id,
            "name": self.name,
            "robot": self.robot,
            "state": str(self.state),
            "priority": self.priority,
            "attempts": self.attempts,
            "max_attempts": self.max_attempts,
            "worker": self.worker,
            "cancel_requested": self.cancel_requested,
            "created_at": self.created_at,
            "started_at": self.started_at,
            "finished_at": self.finished_at,
            "best_chi": finite_or_none(self.best_chi),
            "settings": self.settings,
            "result": self.result,
            "error": self.error,
        }


@dataclass(frozen=True)
class JobEvent:
    """One entry of the event stream: ``id`` is the cursor, ``kind`` e.g. 'iteration'."""

    id: int
    job_id: int
    kind: str
    at: float
    data: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "id": self.id,
            "job_id": self.job_id,
            "kind": self.kind,
            "at": self.at,
            "data": self.data,
        }


@dataclass(frozen=True)
class Claim:
    """A worker's hold on a running job: valid while the row still names this worker+attempt."""

    job_id: int
    worker: str
    attempt: int
