"""Real `gaitstudio worker` processes, real enhancer: exactly once, SIGKILL, cancel, restart."""

from __future__ import annotations

import json
import signal

import numpy as np

from app.cli import main as cli_main
from engine.enhance.refine import subdivide
from engine.formats.document import load_document
from engine.formats.native import save_motion
from engine.jobs import EventFeed, JobState, JobStore
from tests.jobs.procs import (
    LONG,
    TINY,
    all_terminal,
    arm_motion,
    gaitstudio,
    start_serve,
    start_worker,
    wait_for,
    worker_logs,
)


def _history_is_continuous(store: JobStore, job_id: int) -> list:
    history = store.history(job_id)
    assert [h.iteration for h in history] == list(range(len(history)))
    chis = [h.chi for h in history]
    assert all(b <= a for a, b in zip(chis, chis[1:], strict=False)), chis  # best so far
    return history


def _wait_iteration(store: JobStore, job_id: int, at_least: int, timeout: float) -> None:
    feed = EventFeed(store, job_id)

    def reached() -> bool:
        return any(
            e.kind == "iteration" and e.data["iteration"] >= at_least for e in feed.wait(0.2)
        )

    wait_for(reached, timeout, f"job {job_id} iteration {at_least}")


def test_two_workers_run_ten_jobs_each_exactly_once(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        ids = [store.submit(arm_motion(robot), TINY).id for _ in range(10)]
    workers = [
        start_worker(tmp_path, "--exit-when-idle"),
        start_worker(tmp_path, "--exit-when-idle", "--concurrency", "2"),  # two slots
    ]
    for w in workers:
        assert w.wait(240) == 0, worker_logs(tmp_path)
    with JobStore.open(tmp_path) as store:
        for job_id in ids:
            job = store.get(job_id)
            assert job.state == JobState.SUCCEEDED, (job.error, worker_logs(tmp_path))
            assert job.attempts == 1
            starts = [e for e in store.events(job_id=job_id) if e.kind == "started"]
            assert len(starts) == 1
            history = _history_is_continuous(store, job_id)
            assert len(history) == job.result["iterations"] + 1
            assert job.result["chi_final"] == history[-1].chi == job.best_chi


def test_sigkilled_worker_job_is_finished_by_the_other(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        job_id = store.submit(arm_motion(robot), {**LONG, "max_iter": 5}).id
        victim = start_worker(tmp_path)
        _wait_iteration(store, job_id, 1, timeout=120)
        victim.send_signal(signal.SIGKILL)
        victim.wait()
        killed_at = len(store.history(job_id))
        rescuer = start_worker(tmp_path)
        try:
            wait_for(lambda: all_terminal(store, [job_id]), 180, "the re-queued job to end")
        finally:
            rescuer.terminate()
            rescuer.wait(30)
        job = store.get(job_id)
        assert job.state == JobState.SUCCEEDED, (job.error, worker_logs(tmp_path))
        assert job.attempts == 2
        history = _history_is_continuous(store, job_id)
        attempts = [h.attempt for h in history]
        assert attempts == sorted(attempts) and set(attempts) == {1, 2}
        assert attempts.count(1) == killed_at or attempts.count(1) == killed_at + 1
        requeued = [e for e in store.events(job_id=job_id) if e.kind == "requeued"]
        assert len(requeued) == 1 and "stopped heartbeating" in requeued[0].data["reason"]
        assert job.result["chi_initial"] == history[0].chi
        assert job.result["iterations"] == history[-1].iteration == 5
        resumed = [e.data for e in store.events(job_id=job_id) if e.kind == "resumed"]
        assert len(resumed) == 1  # from the checkpoint of the last stored iteration
        assert resumed[0]["chi"] == history[resumed[0]["iteration"]].chi


def test_cancel_stops_a_running_job_and_keeps_its_best_motion(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        job_id = store.submit(arm_motion(robot), {**LONG, "max_iter": 50}).id
        worker = start_worker(tmp_path)
        try:
            _wait_iteration(store, job_id, 1, timeout=120)
            # in-process CLI: a new interpreter's start-up could outlast the job on a busy machine
            assert cli_main(["--data-dir", str(tmp_path), "jobs", "cancel", str(job_id)]) == 0
            wait_for(lambda: all_terminal(store, [job_id]), 60, "the cancelled job to stop")
        finally:
            worker.terminate()
            worker.wait(30)
        job = store.get(job_id)
        assert job.state == JobState.CANCELLED
        assert job.result["status"] == "cancelled" and job.best_motion is not None
        assert len(store.history(job_id)) < 50


def test_cancelled_queued_job_never_runs(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        cancelled = store.submit(arm_motion(robot), TINY).id
        kept = store.submit(arm_motion(robot), TINY).id
        store.cancel(cancelled)
    assert start_worker(tmp_path, "--exit-when-idle").wait(120) == 0
    with JobStore.open(tmp_path) as store:
        assert store.get(cancelled).state == JobState.CANCELLED
        assert not [e for e in store.events(job_id=cancelled) if e.kind == "started"]
        assert store.get(kept).state == JobState.SUCCEEDED


def _stop(proc) -> None:
    proc.send_signal(signal.SIGTERM)
    # 120 s: once, under the whole suite's load on 2 cores, a serve took over 60 s to stop
    assert proc.wait(120) == 0


def test_stopping_and_restarting_serve_keeps_every_job_and_history(tmp_path, robot):
    with JobStore.open(tmp_path) as store:
        ids = [store.submit(arm_motion(robot), {**LONG, "max_iter": 3}).id for _ in range(2)]
        serve = start_serve(tmp_path)  # `gaitstudio serve --workers 1`
        _wait_iteration(store, ids[0], 1, timeout=120)
        _stop(serve)  # SIGTERM: its worker hands the running job back to the queue
        assert not [j for j in store.list() if j.state == JobState.RUNNING]
        before = {i: [h.to_dict() for h in store.history(i)] for i in ids}
        serve = start_serve(tmp_path)
        try:
            wait_for(lambda: all_terminal(store, ids), 180, "both jobs to end after the restart")
        finally:
            _stop(serve)
    for job_id in ids:
        out = gaitstudio(tmp_path, "jobs", "show", str(job_id), "--json")
        shown = json.loads(out.stdout)
        assert shown["state"] == "succeeded" and shown["attempts"] == 1
        chis = [h["chi"] for h in shown["history"]]
        assert [h["iteration"] for h in shown["history"]] == list(range(len(chis)))
        assert shown["history"][: len(before[job_id])] == before[job_id]


def test_submit_wait_watch_show_and_result_through_the_command_line(tmp_path, robot):

    motion_file = tmp_path / "arms.json"
    save_motion(arm_motion(robot), motion_file)
    worker = start_worker(tmp_path)
    try:
        sets = [a for k, v in TINY.items() for a in ("--set", f"{k}={json.dumps(v)}")]
        out = gaitstudio(tmp_path, "jobs", "submit", str(motion_file), *sets, "--wait")
    finally:
        worker.terminate()
        worker.wait(30)
    assert out.returncode == 0, out.stderr + worker_logs(tmp_path)
    assert "queued" in out.stdout and "χ" in out.stdout and "[###" in out.stdout
    assert out.stdout.rstrip().endswith("succeeded")
    watched = gaitstudio(tmp_path, "jobs", "watch", "1", "--json")
    kinds = [json.loads(line)["kind"] for line in watched.stdout.splitlines()]
    assert watched.returncode == 0 and kinds[0] == "submitted" and kinds[-1] == "succeeded"
    assert kinds.count("iteration") >= 2
    shown = gaitstudio(tmp_path, "jobs", "show", "1")
    assert shown.returncode == 0 and "succeeded" in shown.stdout and "iter" in shown.stdout
    result = gaitstudio(tmp_path, "jobs", "result", "1", "-o", str(tmp_path / "out.json"))
    assert result.returncode == 0, result.stderr
    with JobStore.open(tmp_path) as store:
        best = store.get(1).best_motion
    written = load_document(tmp_path / "out.json")  # the drawn motion + the job's program
    assert np.allclose(written.drawn.theta, arm_motion(robot).theta, rtol=0, atol=1e-11)
    assert np.allclose(written.program.motion.theta, best.theta, rtol=0, atol=1e-11)
    assert written.program.parts == 4 and written.program.export_aware  # enhance's defaults
    refined = subdivide(arm_motion(robot), 4)
    assert not np.allclose(best.theta, refined.theta, rtol=0, atol=1e-9)  # it was enhanced
