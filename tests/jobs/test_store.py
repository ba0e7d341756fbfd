"""The job store's transitions: submit, atomic claims, fenced worker writes, re-queue, cancel."""

from __future__ import annotations

import sqlite3
import threading
import time

import pytest

from engine.enhance import EnhanceResult, EnhanceSettings, IterLog, Status
from engine.errors import JobError
from engine.jobs import IterationRecord, JobState, JobStore
from engine.jobs.codec import motion_to_json
from tests.jobs.conftest import same_motion


def _result(motion, chi: float) -> EnhanceResult:
    return EnhanceResult(motion, Status.MAX_ITER, Status.MAX_ITER.message, 3.0, chi, 2, 9, 1.0, ())


def _rec(i: int, attempt: int = 1, chi: float = 1.0) -> IterationRecord:
    log = IterLog(i, chi, 0.1, 0.01, 10 * (i + 1), 0.5 * i, None, False)
    return IterationRecord(log, attempt, time.time())


def test_submitted_job_is_queued_with_its_motion_and_settings(store, home_motion):
    job = store.submit(home_motion, {"method": "lm", "max_iter": 2}, priority=3)
    got = store.get(job.id)
    assert got.state == JobState.QUEUED and got.attempts == 0 and got.priority == 3
    assert same_motion(got.motion, home_motion)
    assert got.settings == {**EnhanceSettings().to_dict(), "method": "lm", "max_iter": 2}
    assert [e.kind for e in store.events(job_id=job.id)] == ["submitted"]


def test_unknown_job_is_a_job_error(store):
    with pytest.raises(JobError, match="no job 42"):
        store.get(42)


def test_claims_follow_priority_then_age(store, home_motion):
    a = store.submit(home_motion, {})
    b = store.submit(home_motion, {}, priority=5)
    c = store.submit(home_motion, {})
    order = [store.claim("w")[0].id for _ in range(3)]
    assert order == [b.id, a.id, c.id]
    assert store.claim("w") is None


def test_concurrent_claims_take_each_job_exactly_once(tmp_path, home_motion):
    with JobStore.open(tmp_path) as s:
        ids = {s.submit(home_motion, {}).id for _ in range(40)}
    taken: list[int] = []
    lock = threading.Lock()

    def claimer(name: str) -> None:
        with JobStore.open(tmp_path) as own:
            while (got := own.claim(name)) is not None:
                with lock:
                    taken.append(got[0].id)

    threads = [threading.Thread(target=claimer, args=(f"w{i}",)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(taken) == sorted(ids)


def test_iterations_and_best_motion_are_recorded_in_order(store, home_motion):
    job = store.submit(home_motion, {})
    _, claim = store.claim("w")
    for i, chi in enumerate([3.0, 2.0, 1.5]):
        assert store.record_iteration(claim, _rec(i, chi=chi), motion_to_json(home_motion), chi)
    assert [h.chi for h in store.history(job.id)] == [3.0, 2.0, 1.5]
    got = store.get(job.id)
    assert got.best_chi == 1.5 and same_motion(got.best_motion, home_motion)
    assert store.finish(claim, JobState.SUCCEEDED, result=_result(home_motion, 1.5))
    done = store.get(job.id)
    assert done.state == JobState.SUCCEEDED and done.result["status"] == "max_iter"
    assert done.result["chi_final"] == 1.5 and done.result["attempt"] == 1
    assert "trace" not in done.result and same_motion(done.best_motion, home_motion)


def test_stale_job_is_requeued_and_the_old_claim_is_fenced_off(store, home_motion):
    job = store.submit(home_motion, {}, max_attempts=2)
    _, old = store.claim("dead")
    store.record_iteration(old, _rec(0), motion_to_json(home_motion), 1.0)
    time.sleep(0.05)
    assert store.requeue_stale(0.01) == [job.id]
    assert store.get(job.id).state == JobState.QUEUED
    _, new = store.claim("alive")
    assert new.attempt == 2
    assert not store.heartbeat(old)
    assert not store.record_iteration(old, _rec(1), motion_to_json(home_motion), 0.5)
    assert not store.finish(old, JobState.SUCCEEDED)
    assert store.heartbeat(new) and store.holds(new)
    assert [h.attempt for h in store.history(job.id)] == [1]


def test_stale_job_out_of_attempts_fails_with_the_reason(store, home_motion):
    job = store.submit(home_motion, {}, max_attempts=1)
    store.claim("dead")
    time.sleep(0.05)
    store.requeue_stale(0.01)
    got = store.get(job.id)
    assert got.state == JobState.FAILED
    assert "stopped heartbeating" in got.error and "retry limit" in got.error


def test_live_heartbeat_keeps_the_job(store, home_motion):
    store.submit(home_motion, {})
    _, claim = store.claim("w")
    assert store.requeue_stale(60.0) == []
    assert store.holds(claim)


def test_cancel_queued_job_is_immediate(store, home_motion):
    job = store.submit(home_motion, {})
    assert store.cancel(job.id).state == JobState.CANCELLED
    assert store.claim("w") is None


def test_cancel_running_job_asks_its_worker(store, home_motion):
    job = store.submit(home_motion, {})
    _, claim = store.claim("w")
    got = store.cancel(job.id)
    assert got.state == JobState.RUNNING and got.cancel_requested
    assert store.cancel_requested(claim)


def test_cancel_of_finished_job_is_refused(store, home_motion):
    job = store.submit(home_motion, {})
    _, claim = store.claim("w")
    store.finish(claim, JobState.SUCCEEDED, result=_result(home_motion, 1.0))
    with pytest.raises(JobError, match="already succeeded"):
        store.cancel(job.id)


def test_release_requeues_without_spending_an_attempt(store, home_motion):
    job = store.submit(home_motion, {})
    _, claim = store.claim("w")
    assert store.release(claim, "shutdown")
    got = store.get(job.id)
    assert got.state == JobState.QUEUED and got.attempts == 0


def test_invalid_max_attempts_is_refused(store, home_motion):
    with pytest.raises(JobError, match="max_attempts"):
        store.submit(home_motion, {}, max_attempts=0)


def test_list_filters_by_state(store, home_motion):
    a = store.submit(home_motion, {})
    b = store.submit(home_motion, {})
    store.cancel(a.id)
    assert [j.id for j in store.list(["queued"])] == [b.id]
    assert [j.id for j in store.list()] == [b.id, a.id]


def test_unreadable_columns_make_a_failed_job_with_the_reason_not_an_exception(store, home_motion):
    bad = store.submit(home_motion, {}).id
    good = store.submit(home_motion, {}).id
    with sqlite3.connect(store.path) as db:
        db.execute("UPDATE jobs SET result = '[1, 2', priority = 'high' WHERE id = ?", (bad,))
        db.execute("UPDATE events SET data = '{oops' WHERE job_id = ?", (bad,))
    db.close()
    job = store.get(bad)
    assert job.state == JobState.FAILED and job.defect is not None
    assert "result: result column is not JSON" in job.error and "priority" in job.error
    assert [j.id for j in store.list()] == [good, bad]
    assert "unreadable" in store.events(job_id=bad)[0].data
    claimed, claim = store.claim("w")  # the bad row is marked failed on the way, good is taken
    assert claimed.id == good and claim.attempt == 1
    assert [e.kind for e in store.events(job_id=bad)][-1] == "failed"
