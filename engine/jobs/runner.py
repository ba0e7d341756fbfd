"""Runs one claimed job through the enhancer: heartbeats, history, cancellation, resume.

A resumed attempt (the previous worker died) starts from the best motion so far with the
iteration budget that is left, and numbers its iterations after the last stored one, so the χ
history stays one continuous series; its own iteration 0 (the χ of that same best motion) is
already in the history and is not stored twice.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from enum import Enum
from typing import Any

from engine.errors import StudioError
from engine.jobs.codec import finite_or_none, motion_to_json
from engine.jobs.model import Claim, IterationRecord, Job, JobState
from engine.jobs.store import JobStore

log = logging.getLogger(__name__)

# Enhancer outcomes that mean the job could not do its work (the others are a finished run).
FAILED_STATUSES = frozenset({"initial_fall"})

_ROBOTS: dict[str, Any] = {}
_ROBOTS_LOCK = threading.Lock()


def cached_robot(name: str, spec: dict | None = None) -> Any:
    """The loaded robot ``name`` (or the model ``spec`` describes: overlay, --set values),
    loaded once per process (model compilation is not free)."""
    from engine.robot import load_robot, load_robot_spec

    key = name if not spec else f"{name}|{spec.get('model_id')}"
    with _ROBOTS_LOCK:
        if key not in _ROBOTS:
            _ROBOTS[key] = load_robot_spec(spec) if spec else load_robot(name)
        return _ROBOTS[key]


class _Heartbeat:
    """Touches the claim every ``interval`` [s] on its own thread; notes when the claim is lost."""

    def __init__(self, store: JobStore, claim: Claim, interval: float) -> None:
        self.lost = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(store, claim, interval), daemon=True, name="job-heartbeat"
        )
        self._thread.start()

    def _run(self, store: JobStore, claim: Claim, interval: float) -> None:
        while not self._done.wait(interval):
            if not store.heartbeat(claim):
                log.warning("job %d: claim lost (re-queued elsewhere)", claim.job_id)
                self.lost.set()
                return

    def close(self) -> None:
        """Stop beating."""
        self._done.set()
        self._thread.join()


def run_claimed(
    store: JobStore,
    job: Job,
    claim: Claim,
    *,
    heartbeat_interval: float,
    shutdown: threading.Event | None = None,
    backend: Any = None,
) -> JobState | None:
    """Run the claimed ``job`` to an end state; returns it (None if released or lost)."""
    history = store.history(job.id)
    beat = _Heartbeat(store, claim, heartbeat_interval)
    try:
        return _run(store, job, claim, history, beat, shutdown or threading.Event(), backend)
    except StudioError as e:
        log.warning("job %d failed: %s", job.id, e)
        store.finish(claim, JobState.FAILED, error=f"{type(e).__name__}: {e}")
        return JobState.FAILED
    except Exception as e:  # a bug must fail the job with its reason, not kill the worker
        log.exception("job %d: internal error", job.id)
        store.finish(claim, JobState.FAILED, error=f"internal error: {type(e).__name__}: {e}")
        return JobState.FAILED
    finally:
        beat.close()


def _run(
    store: JobStore,
    job: Job,
    claim: Claim,
    history: list[IterationRecord],
    beat: _Heartbeat,
    shutdown: threading.Event,
    backend: Any,
) -> JobState | None:
    from engine.enhance import EnhanceSettings, enhance

    spec = job.settings.get(
        "robot_model"
    )  # the model the job was submitted for, if not the table's
    settings = EnhanceSettings.from_dict(
        {k: v for k, v in job.settings.items() if k != "robot_model"}
    )
    resumed = bool(history) and job.best_motion_json is not None
    done = history[-1].iteration if resumed else 0
    if resumed:
        left = settings.max_iter - done
        if left <= 0:  # the previous attempt died between its last iteration and finishing
            result = _result_from_history(history, "max_iter", "budget spent before the restart")
            store.finish(claim, JobState.SUCCEEDED, result=result)
            return JobState.SUCCEEDED
        settings = dataclasses.replace(settings, max_iter=left)
        log.info("job %d: attempt %d resumes after iteration %d", job.id, claim.attempt, done)

    def on_iteration(it: Any) -> None:
        number = done + int(it.iteration)
        if resumed and number <= done:  # the χ of the stored best motion, evaluated again
            store.note(job.id, "resumed", iteration=done, chi=float(it.chi), stored=history[-1].chi)
            return
        rec = IterationRecord(
            iteration=number,
            attempt=claim.attempt,
            chi=float(it.chi),
            grad_norm=finite_or_none(it.grad_norm),
            step=finite_or_none(it.step),
            simulations=int(it.simulations),
            wall_time=float(it.wall_time),
            fell=bool(it.fell),
            at=time.time(),
        )
        if not store.record_iteration(claim, rec, motion_to_json(it.motion), float(it.chi)):
            beat.lost.set()

    def should_stop() -> bool:
        return beat.lost.is_set() or shutdown.is_set() or store.cancel_requested(claim)

    robot = cached_robot(job.robot, spec)
    hooks = {"iter_callback": on_iteration, "should_stop": should_stop, "backend": backend}
    # a resumed attempt starts at the best motion, still scored against the motion that was drawn
    start = job.best_motion if resumed else None
    res = enhance(robot, job.motion, settings, start=start, **hooks)
    return _conclude(store, claim, history, res, beat, shutdown)


def _conclude(
    store: JobStore,
    claim: Claim,
    history: list[IterationRecord],
    res: Any,
    beat: _Heartbeat,
    shutdown: threading.Event,
) -> JobState | None:
    """Store the enhancer's outcome as the job's end state (or hand the job back)."""
    if beat.lost.is_set() or not store.holds(claim):
        log.warning("job %d: finished after losing its claim; result dropped", claim.job_id)
        return None
    cancelled = store.cancel_requested(claim)
    if shutdown.is_set() and not cancelled:
        store.release(claim, "worker shutting down")
        return None
    prior = [h for h in history if h.attempt < claim.attempt]
    result = {
        "status": _status_name(res.status),
        "message": str(res.message),
        "chi_initial": prior[0].chi if prior else finite_or_none(res.chi_initial),
        "chi_final": finite_or_none(res.chi_final),
        "iterations": (prior[-1].iteration if prior else 0) + int(res.iterations),
        "simulations": _total(prior, "simulations") + int(res.simulations),
        "wall_time": _total(prior, "wall_time") + float(res.wall_time),
        "attempt": claim.attempt,
    }
    state = JobState.CANCELLED if cancelled else JobState.SUCCEEDED
    error = None
    if result["status"] in FAILED_STATUSES and not cancelled:
        state, error = JobState.FAILED, str(res.message)
    best = motion_to_json(res.motion)
    store.finish(claim, state, result=result, best_motion_json=best, error=error)
    log.info("job %d %s: chi %s -> %s", claim.job_id, state, result["chi_initial"], res.chi_final)
    return state


def _status_name(status: Any) -> str:
    return str(status.value if isinstance(status, Enum) else status)


def _result_from_history(history: list[IterationRecord], status: str, message: str) -> dict:
    return {
        "status": status,
        "message": message,
        "chi_initial": history[0].chi,
        "chi_final": min(h.chi for h in history),
        "iterations": history[-1].iteration,
        "simulations": _total(history, "simulations"),
        "wall_time": _total(history, "wall_time"),
        "attempt": history[-1].attempt,
    }


def _total(history: list[IterationRecord], field: str) -> float:
    """Sum over attempts of a per-attempt running total (IterLog counts are since its start)."""
    last: dict[int, float] = {}
    for h in history:
        last[h.attempt] = getattr(h, field)
    return sum(last.values())
