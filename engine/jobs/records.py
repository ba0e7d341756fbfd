"""The job store's values: a job, its iteration history rows, its events, a worker's claim."""

from __future__ import annotations

import dataclasses
import math
import sqlite3
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from engine.enhance import EnhanceSettings
from engine.enhance.program import attach_result
from engine.enhance.result import IterLog
from engine.enhance.state import OptimiserState
from engine.errors import JobError
from engine.jobs.codec import (
    document_from_json,
    json_object,
    motion_from_json,
    state_from_json,
)
from engine.jobs.submission import ROBOT_MODEL_KEY
from engine.jsonsafe import finite_or_none
from engine.motion import Motion
from engine.program import BoardProgram, MotionDocument
from engine.robot import cached_robot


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
    """One enhancer iteration of a job: the enhancer's own IterLog (numbered in the job's one
    series, without its motion and state, which the job keeps only for its latest iteration),
    the attempt that ran it and when it was stored (Unix time [s]).

    ``simulations`` and ``wall_time`` [s] count from the start of that attempt.
    """

    log: IterLog
    attempt: int
    at: float

    @property
    def iteration(self) -> int:
        """0 for the initial motion, then 1, 2, … across attempts."""
        return self.log.iteration

    @property
    def chi(self) -> float:
        """χ of the best motion so far (+inf for an initial fall)."""
        return self.log.chi

    @property
    def grad_norm(self) -> float | None:
        """‖∇χ‖ in the scaled space (None at iteration 0)."""
        return finite_or_none(self.log.grad_norm)

    @property
    def step(self) -> float | None:
        """Length of the accepted step in the scaled space (None if not finite)."""
        return finite_or_none(self.log.step)

    @property
    def simulations(self) -> int:
        """Simulations used so far in this attempt."""
        return self.log.simulations

    @property
    def wall_time(self) -> float:
        """Seconds since this attempt's enhancer started [s]."""
        return self.log.wall_time

    @property
    def fell(self) -> bool:
        """Whether that motion falls (only an initial motion outside D)."""
        return self.log.fell

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (times [s], ``at`` is Unix time [s]; χ None if not finite: a fall)."""
        return {**self.log.to_dict(), "attempt": self.attempt, "at": self.at}

    def row(self) -> tuple[Any, ...]:
        """The ``iterations`` columns after job_id, in :data:`ITERATION_COLUMNS` order."""
        d = {**self.to_dict(), "chi": float(self.chi)}  # SQLite REAL keeps +inf (a fall)
        return tuple(d[k] for k in ITERATION_COLUMNS)

    @classmethod
    def from_row(cls, row: sqlite3.Row) -> IterationRecord:
        """From an ``iterations`` row."""
        log = IterLog(
            iteration=int(row["iteration"]),
            chi=math.inf if row["chi"] is None else float(row["chi"]),
            grad_norm=math.nan if row["grad_norm"] is None else float(row["grad_norm"]),
            step=math.nan if row["step"] is None else float(row["step"]),
            simulations=int(row["simulations"]),
            wall_time=float(row["wall_time"]),
            motion=None,
            fell=bool(row["fell"]),
        )
        return cls(log, int(row["attempt"]), float(row["at"]))


ITERATION_COLUMNS = (
    "iteration", "attempt", "chi", "grad_norm", "step", "simulations", "wall_time", "fell", "at",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class Job:
    """A job as stored: input, settings (EnhanceSettings.to_dict()), state and outcome.

    Times are Unix times [s]; ``result`` is the final summary (status, χ, counts) or None.
    ``defect`` says why the row cannot be read (then ``state`` is shown as failed with the
    reason in ``error``, and a worker marks it so instead of running it); None for a sound row.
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
    checkpoint_json: str | None = field(default=None, repr=False)
    defect: str | None = None

    @property
    def motion(self) -> Motion:
        """The input motion (JobError if the stored one is unreadable)."""
        return motion_from_json(self.motion_json, f"job {self.id}'s motion")

    @property
    def program(self) -> BoardProgram | None:
        """The board program submitted with the motion (the warm start), or None."""
        return document_from_json(self.motion_json, f"job {self.id}'s motion").program

    def robot_model(self) -> Any:
        """The robot model the job runs on (the table's, or the spec it was submitted with)."""

        return cached_robot(self.robot, self.settings.get(ROBOT_MODEL_KEY))

    def document(self, robot: Any = None) -> MotionDocument:
        """The job's outcome as a document: its drawn motion untouched with the best motion so
        far (the result once succeeded) attached as the board program, with its provenance
        (``robot``: the model it is for, default :meth:`robot_model`); JobError before any."""

        best = self.best_motion
        if best is None:
            raise JobError(f"job {self.id} has no motion yet (state {self.state})")
        values = {k: v for k, v in self.settings.items() if k != ROBOT_MODEL_KEY}
        settings = EnhanceSettings.from_dict(values)
        chi = self.best_chi
        if self.state == JobState.SUCCEEDED and self.result is not None:
            chi = self.result.get("chi_final", chi)
        robot = self.robot_model() if robot is None else robot
        return attach_result(robot, self.motion, best, settings, chi)

    @property
    def best_motion(self) -> Motion | None:
        """The best motion found so far (the result once succeeded), or None before any."""
        if not self.best_motion_json:
            return None
        return motion_from_json(self.best_motion_json, f"job {self.id}'s best motion")

    @property
    def checkpoint(self) -> OptimiserState | None:
        """The optimiser's state after the latest stored iteration (None before any)."""
        return state_from_json(self.checkpoint_json) if self.checkpoint_json else None

    @classmethod
    def from_row(cls, row: sqlite3.Row) -> Job:
        """From a ``jobs`` row; a row that cannot be read gives a failed Job with ``defect``."""
        problems: list[str] = []

        def read(what: str, convert: Any, column: str, default: Any) -> Any:
            try:
                return convert(row[column])
            except (JobError, TypeError, ValueError) as e:
                problems.append(f"{what}: {e}")
                return default

        def obj(column: str) -> Any:
            return lambda text: json_object(text, f"{column} column")

        keys = row.keys()
        job_id = int(row["id"])
        state = read("state", JobState, "state", JobState.FAILED)
        settings = read("settings", obj("settings"), "settings", None) or {}
        if row["settings"] is None:
            problems.append("settings: missing")
        job = cls(
            id=job_id,
            name=read("name", _text, "name", ""),
            robot=read("robot", _text, "robot", ""),
            state=state,
            priority=read("priority", int, "priority", 0),
            motion_json=row["motion"] if isinstance(row["motion"], str) else "",
            settings=settings,
            attempts=read("attempts", int, "attempts", 0),
            max_attempts=read("max_attempts", int, "max_attempts", 1),
            worker=row["worker"],
            heartbeat_at=read("heartbeat_at", _opt_float, "heartbeat_at", None),
            cancel_requested=bool(row["cancel_requested"]),
            created_at=read("created_at", float, "created_at", 0.0),
            started_at=read("started_at", _opt_float, "started_at", None),
            finished_at=read("finished_at", _opt_float, "finished_at", None),
            best_motion_json=row["best_motion"] if isinstance(row["best_motion"], str) else None,
            best_chi=read("best_chi", _opt_float, "best_chi", None),
            result=read("result", obj("result"), "result", None),
            error=row["error"] if isinstance(row["error"], str) else None,
            checkpoint_json=row["checkpoint"] if "checkpoint" in keys else None,
        )
        if not isinstance(row["motion"], str):
            problems.append("motion: missing or not text")
        if not problems:
            return job
        defect = f"unreadable job row {job_id}: " + "; ".join(problems)
        error = defect if not job.error else f"{defect} (before: {job.error})"
        return dataclasses.replace(job, state=JobState.FAILED, error=error, defect=defect)

    def program_summary(self) -> dict[str, Any]:
        """The board program the job makes: parts per drawn phase, board format, profile (None:
        the board's default), export_aware, and χ against the drawn motion (the result's, else
        the best so far; None before any)."""
        s = self.settings
        chi = self.best_chi
        if self.result and self.result.get("chi_final") is not None:
            chi = float(self.result["chi_final"])
        return {
            "parts": s.get("subdivide", 1),
            "board_format": s.get("export_format") or "hth-csv",
            "profile": s.get("export_profile"),
            "export_aware": bool(s.get("export_aware")),
            "chi": finite_or_none(chi),
        }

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


def _text(v: Any) -> str:
    if not isinstance(v, str):
        raise TypeError(f"expected text, got {type(v).__name__}")
    return v


def _opt_float(v: Any) -> float | None:
    return None if v is None else float(v)
