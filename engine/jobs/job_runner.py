"""Runs one claimed job through the enhancer: heartbeats, history, cancellation, resume.

Every iteration is stored with the optimiser's state after it (``jobs.checkpoint``, one
transaction with the history row and the best motion). A resumed attempt (the previous worker
died) continues from that state with ``enhance(..., start=program, resume=state)`` (the start: a
board program submitted with the motion, else the drawn motion): the same iterates, the same
χ, iterations numbered on, so the history is one continuous series and the job ends exactly where
an uninterrupted run ends. (A job begun by a gaitstudio without checkpoints resumes the old way,
from its best motion with the iteration budget that is left.)
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from typing import TYPE_CHECKING

from engine.enhance import EnhanceResult, EnhanceSettings, IterLog, Status
from engine.enhance.program import warm_start
from engine.errors import JobError, StudioError
from engine.jobs.codec import motion_to_json, state_to_json
from engine.jobs.records import Claim, IterationRecord, Job, JobState
from engine.jobs.store import JobStore
from engine.jobs.submission import ROBOT_MODEL_KEY
from engine.jsonsafe import finite_or_none
from engine.program import MotionDocument

if TYPE_CHECKING:
    from engine.enhance.backend import Backend

log = logging.getLogger(__name__)

# Enhancer outcomes that mean the job could not do its work (the others are a finished run).
FAILED_STATUSES = frozenset({Status.INITIAL_FALL})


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
    backend: Backend | None = None,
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
    backend: Backend | None,
) -> JobState | None:
    spec = job.settings.get(ROBOT_MODEL_KEY)  # the model it was submitted for, if not the table's
    settings = EnhanceSettings.from_dict(
        {k: v for k, v in job.settings.items() if k != ROBOT_MODEL_KEY}
    )
    motion = job.motion
    program = job.program  # submitted with a board program: the search starts from it
    state = job.checkpoint if history else None
    legacy = bool(history) and state is None and job.best_motion_json is not None
    offset = history[-1].iteration if legacy else 0  # numbering of a resumed legacy attempt
    if state is not None:
        store.note(job.id, "resumed", iteration=state.iteration, chi=finite_or_none(state.chi))
        log.info("job %d: attempt %d resumes after iteration %d", job.id, claim.attempt,
                 state.iteration)  # fmt: skip
    elif legacy:
        left = settings.max_iter - offset
        if left <= 0:  # the previous attempt died between its last iteration and finishing
            result = _result_from_history(history, job, Status.MAX_ITER)
            store.finish(claim, JobState.SUCCEEDED, result=result)
            return JobState.SUCCEEDED
        settings = dataclasses.replace(settings, max_iter=left)

    def on_iteration(it: IterLog) -> None:
        number = offset + it.iteration
        if legacy and number <= offset:  # the χ of the stored best motion, evaluated again
            store.note(job.id, "resumed", iteration=offset, chi=float(it.chi))
            return
        rec = IterationRecord(
            dataclasses.replace(it, iteration=number, motion=None, state=None),
            claim.attempt,
            time.time(),
        )
        if it.motion is None:
            raise JobError("the enhancer reported an iteration without its motion")
        checkpoint = state_to_json(it.state) if it.state is not None and not legacy else None
        if not store.record_iteration(
            claim, rec, motion_to_json(it.motion), float(it.chi), checkpoint
        ):
            beat.lost.set()

    def should_stop() -> bool:
        return beat.lost.is_set() or shutdown.is_set() or store.cancel_requested(claim)

    # lazy on purpose: engine.jobs is meant to import without MuJoCo/Pinocchio (loaded per job)
    from engine.enhance.driver import enhance  # noqa: PLC0415
    from engine.robot import cached_robot  # noqa: PLC0415

    robot = cached_robot(job.robot, spec)
    res = enhance(
        robot,
        motion,
        settings,
        iter_callback=on_iteration,
        should_stop=should_stop,
        backend=backend,
        start=_start(job, motion, program, settings, legacy),  # resumed: the same start
        resume=state,
    )
    return _conclude(store, claim, history, res, offset, beat, shutdown)


def _start(job: Job, motion, program, settings: EnhanceSettings, legacy: bool):
    """Where the job's run starts: a legacy resume's best motion, else the submitted program
    (as ``gaitstudio enhance`` warm-starts; a checkpoint's iterate is relative to it), else the
    drawn motion (None). Whatever the start, χ is scored against the drawn motion."""

    if legacy:
        return job.best_motion
    return warm_start(MotionDocument(motion, program), settings.subdivide)


def _conclude(
    store: JobStore,
    claim: Claim,
    history: list[IterationRecord],
    res: EnhanceResult,
    offset: int,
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
    result = _over_attempts(res, [h for h in history if h.attempt < claim.attempt], offset)
    state = JobState.CANCELLED if cancelled else JobState.SUCCEEDED
    error = None
    if res.status in FAILED_STATUSES and not cancelled:
        state, error = JobState.FAILED, res.message
    store.finish(claim, state, result=result, error=error)
    log.info("job %d %s: chi %s -> %s", claim.job_id, state, result.chi_initial, res.chi_final)
    return state


def _over_attempts(res: EnhanceResult, prior: list[IterationRecord], offset: int) -> EnhanceResult:
    """The enhancer's result of this attempt with χ_initial and the counts of the whole job
    (its trace is the job's stored history, so it is not repeated)."""
    if not prior:
        return dataclasses.replace(res, iterations=offset + res.iterations, trace=())
    return dataclasses.replace(
        res,
        chi_initial=prior[0].chi,
        iterations=offset + res.iterations,
        simulations=int(_total(prior, "simulations")) + res.simulations,
        wall_time=_total(prior, "wall_time") + res.wall_time,
        trace=(),
    )


def _result_from_history(history: list[IterationRecord], job: Job, status: Status) -> EnhanceResult:
    """The result of a legacy job whose budget was spent before its worker died."""
    best = job.best_motion
    if best is None:
        raise JobError(f"job {job.id}: history without a best motion")
    return EnhanceResult(
        motion=best,
        status=status,
        message=status.message,
        chi_initial=history[0].chi,
        chi_final=min(h.chi for h in history),
        iterations=history[-1].iteration,
        simulations=int(_total(history, "simulations")),
        wall_time=_total(history, "wall_time"),
        trace=(),
    )


def _total(history: list[IterationRecord], field: str) -> float:
    """Sum over attempts of a per-attempt running total (IterLog counts are since its start)."""
    last: dict[int, float] = {}
    for h in history:
        last[h.attempt] = getattr(h, field)
    return sum(last.values())
