"""Worker processes SIGKILLed at each of their job-store writes in turn, and at random times:
every job ends, its χ history is one series 0…n, and its result is the uninterrupted run's.

The fault point is the store's write path (engine/jobs/faults.py): a worker started with
``GAITSTUDIO_FAULT_KILL_AT_WRITE=N`` (or ``N:after``) SIGKILLs itself just before (after) the
commit of its N-th job write. An uninterrupted job (same motion, same settings) in the same store
is the reference; a resumed job must match it to 1e-9 (it matches bit for bit: the optimiser's
state is resumed, not re-derived).
"""

from __future__ import annotations

import random
import time

from engine.jobs import JobState, JobStore
from engine.jobs.faults import FAULT_ENV
from tests.jobs.procs import TINY, arm_motion, start_worker, wait_for, worker_logs

STALE = 1.0  # [s] a killed worker's job is re-queued this long after its last heartbeat
ENV = {"GAITSTUDIO_HEARTBEAT": "0.2", "GAITSTUDIO_STALE_AFTER": str(STALE)}
# claim, iteration 0, 1, 2, finish: the five counted writes of a fresh job's worker
SETTINGS = {**TINY, "max_iter": 2, "gtol": 0.0, "ftol": 0.0}
WRITES = 5


def _wait_not_running(store: JobStore, ids: list[int]) -> None:
    """Until no job in ``ids`` is held by a live-looking worker (all stale or not running)."""

    def settled() -> bool:
        jobs = [store.get(i) for i in ids]
        now = time.time()
        return all(
            j.state != JobState.RUNNING or now - (j.heartbeat_at or 0.0) > STALE + 0.2 for j in jobs
        )

    wait_for(settled, 30, "killed workers' jobs to go stale")


def _holds(store: JobStore, job_id: int, proc) -> bool:
    """True once worker process ``proc`` runs the job (or has ended)."""
    worker = store.get(job_id).worker or ""
    return worker.endswith(f":{proc.pid}/0") or proc.poll() is not None


def _check_like_reference(store: JobStore, job_id: int, ref_id: int) -> None:
    ref, job = store.get(ref_id), store.get(job_id)
    assert job.state == JobState.SUCCEEDED, (job_id, job.error)
    history, ref_history = store.history(job_id), store.history(ref_id)
    assert [h.iteration for h in history] == list(range(SETTINGS["max_iter"] + 1))
    events = [e.data["iteration"] for e in store.events(job_id=job_id) if e.kind == "iteration"]
    assert events == [h.iteration for h in history]  # no gap, no duplicate in the stream either
    for h, r in zip(history, ref_history, strict=True):
        assert abs(h.chi - r.chi) <= 1e-9, (job_id, h.iteration, h.chi, r.chi)
    assert abs(job.result["chi_final"] - ref.result["chi_final"]) <= 1e-9
    assert job.result["iterations"] == ref.result["iterations"] == SETTINGS["max_iter"]
    assert job.best_motion_json == ref.best_motion_json  # the very same motion


def test_workers_killed_at_every_write_and_at_random_times_end_like_an_uninterrupted_run(
    tmp_path, robot
):
    motion = arm_motion(robot)
    points = [f"{n}:{when}" for n in range(1, WRITES + 1) for when in ("before", "after")]
    killed: list[int] = []
    with JobStore.open(tmp_path) as store:
        ref_id = store.submit(motion, SETTINGS, priority=-1, name="reference").id
        for i, point in enumerate(points, start=1):
            # a fresh job that outranks every earlier one: this victim's writes are its writes
            job_id = store.submit(motion, SETTINGS, priority=i, name=point).id
            killed.append(job_id)
            _wait_not_running(store, killed)
            victim = start_worker(
                tmp_path, "--max-jobs", "1", "--exit-when-idle", env={**ENV, FAULT_ENV: point}
            )
            assert victim.wait(300) == -9, (point, worker_logs(tmp_path))

        # a resumed attempt's own write, its `resumed` note: killed before and after its commit
        note_id = store.submit(motion, SETTINGS, priority=50, max_attempts=10, name="note").id
        for point in ("3:after", "2:before", "2:after"):  # after iteration 1; then the note
            _wait_not_running(store, [*killed, note_id])
            victim = start_worker(
                tmp_path, "--max-jobs", "1", "--exit-when-idle", env={**ENV, FAULT_ENV: point}
            )
            assert victim.wait(300) == -9, (point, worker_logs(tmp_path))

        # random times: three workers in a row killed somewhere inside the same job's attempts
        rand_id = store.submit(motion, SETTINGS, priority=100, max_attempts=10, name="rand").id
        rng = random.Random(19)
        for _ in range(3):
            _wait_not_running(store, [*killed, note_id, rand_id])
            victim = start_worker(tmp_path, "--max-jobs", "1", "--exit-when-idle", env=ENV)
            wait_for(lambda v=victim: _holds(store, rand_id, v), 300, "the victim's claim")
            time.sleep(rng.uniform(0.0, 1.5))
            victim.kill()
            victim.wait()
        _wait_not_running(store, [*killed, note_id, rand_id])

        rescuer = start_worker(tmp_path, "--exit-when-idle", env=ENV)
        assert rescuer.wait(600) == 0, worker_logs(tmp_path)
        _check_like_reference(store, ref_id, ref_id)
        assert store.get(ref_id).attempts == 1
        for job_id in [*killed, note_id, rand_id]:
            _check_like_reference(store, job_id, ref_id)
        # a checkpoint existed (iteration 0 committed, job not finished): resumed from it
        with_checkpoint = {
            job_id
            for job_id, point in zip(killed, points, strict=True)
            if point not in ("1:before", "1:after", "2:before", f"{WRITES}:after")
        }
        resumed = {e.job_id for e in store.events() if e.kind == "resumed"}
        assert with_checkpoint <= resumed and ref_id not in resumed
        notes = [e for e in store.events(job_id=note_id) if e.kind == "resumed"]
        assert len(notes) == 2  # the one killed before its commit left nothing behind
