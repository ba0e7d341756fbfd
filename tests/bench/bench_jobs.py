"""Job overhead: an enhancement run as a job versus the same run called directly (goal ≤ 1.05).

Measured in one run on the same motion and settings, interleaved (the order rotates each round),
best of ``REPEATS`` and the median of each round's ratio:

- direct: ``enhance(robot, motion, settings)`` in this process (the baseline);
- job, warm worker process: ``gaitstudio worker`` already running (it has done one warm-up job),
  timed from ``submit`` until the job's terminal event reaches this process's event feed;
- job, in-process worker: the same through :class:`engine.jobs.Worker` in this process (store,
  heartbeats, per-iteration history and best motion, no process boundary).
"""

from __future__ import annotations

import json
import logging
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from engine.enhance import EnhanceSettings, IterLog, enhance
from engine.jobs import EventFeed, IterationRecord, JobState, JobStore, Worker, WorkerSettings
from engine.jobs.codec import motion_to_json
from engine.jobs.events import TERMINAL_KINDS
from engine.motion import Motion
from engine.robot import load_robot

log = logging.getLogger(__name__)

REPEATS = 3
SETTINGS = {"method": "lm", "max_iter": 12, "free_keyframes": [1], "gtol": 0.0, "ftol": 0.0}
WARMUP = {**SETTINGS, "max_iter": 1, "free_joints": ["left_shoulder_roll"], "free_intervals": []}


def bench_motion(robot) -> Motion:
    """Standing, arms swung out and back with a knee dip: 2 phases of 0.4 s."""
    theta = np.tile(robot.joints.home, (3, 1))
    for name, angle in (("left_shoulder_roll", 1.2), ("right_shoulder_roll", 1.2)):
        theta[1, robot.joints.index(name)] = angle
    return Motion(robot.name, robot.joints.names, theta, [0.4, 0.4], ("left_foot",) * 2, name="b")


def _direct(robot, motion: Motion) -> tuple[float, float]:
    t0 = time.perf_counter()
    res = enhance(robot, motion, EnhanceSettings.from_dict(SETTINGS))
    return time.perf_counter() - t0, res.chi_final


def _wait_terminal(store: JobStore, job_id: int, timeout: float = 900.0) -> None:
    feed = EventFeed(store, job_id)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if any(e.kind in TERMINAL_KINDS for e in feed.wait(1.0)):
            return
    raise RuntimeError(f"job {job_id} did not end within {timeout} s")


def _as_job(store: JobStore, motion: Motion) -> tuple[float, float]:
    t0 = time.perf_counter()
    job = store.submit(motion, SETTINGS)
    _wait_terminal(store, job.id)
    wall = time.perf_counter() - t0
    done = store.get(job.id)
    if done.state != JobState.SUCCEEDED:
        raise RuntimeError(f"bench job {job.id} {done.state}: {done.error}")
    return wall, done.result["chi_final"]


def _in_process(store_path: Path, motion: Motion) -> tuple[float, float]:
    with JobStore(store_path) as store:
        t0 = time.perf_counter()
        job = store.submit(motion, SETTINGS)
        Worker(store_path, WorkerSettings(exit_when_idle=True)).run()
        wall = time.perf_counter() - t0
        return wall, store.get(job.id).result["chi_final"]


def _bookkeeping_per_iteration(store_path: Path, motion: Motion, n: int = 200) -> float:
    """Wall time [s] of one iteration's store write (history row, best motion, event)."""
    with JobStore(store_path) as store:
        store.submit(motion, SETTINGS)
        _, claim = store.claim("bench")
        text = motion_to_json(motion)
        t0 = time.perf_counter()
        for i in range(n):
            log_i = IterLog(i, 1.0 / (i + 1), 0.1, 0.01, 27 * i, 0.5 * i, None, False)
            rec = IterationRecord(log_i, 1, 0.0)
            store.record_iteration(claim, rec, text, rec.chi)
        return (time.perf_counter() - t0) / n


def main(results_dir: Path) -> None:
    """Run the comparison; write results/bench_jobs.{md,json} and print the table."""
    robot = load_robot("khr1-21")
    motion = bench_motion(robot)
    data = Path(tempfile.mkdtemp(prefix="gs-bench-jobs-"))
    times: dict[str, list[float]] = {"direct": [], "job_process": [], "job_in_process": []}
    chis: dict[str, float] = {}
    env = {**os.environ, "GAITSTUDIO_POLL": "0.1"}
    cmd = [sys.executable, "-m", "app", "--data-dir", str(data / "proc"), "worker"]
    (data / "proc").mkdir()
    with JobStore.open(data / "proc") as store:
        worker = subprocess.Popen(
            cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        try:
            _wait_terminal(store, store.submit(motion, WARMUP).id)  # imports and robot loaded
            _direct(robot, motion)  # warm this process the same way
            runs = [
                ("direct", lambda: _direct(robot, motion)),
                ("job_process", lambda: _as_job(store, motion)),
                ("job_in_process", lambda: _in_process(data / "inproc.sqlite3", motion)),
            ]
            for r in range(REPEATS):
                for key, run in runs[r % 3 :] + runs[: r % 3]:  # rotate: no variant always first
                    wall, chis[key] = run()
                    times[key].append(wall)
                    log.info("%s: %.2f s (chi %.6g)", key, wall, chis[key])
        finally:
            worker.send_signal(signal.SIGTERM)
            worker.wait(60)
    per_iter = _bookkeeping_per_iteration(data / "book.sqlite3", motion)
    _report(results_dir, times, chis, per_iter)


def _report(
    results_dir: Path, times: dict[str, list[float]], chis: dict[str, float], per_iter: float
) -> None:
    base = min(times["direct"])
    rows = [(k, min(v), min(v) / base, chis[k]) for k, v in times.items()]
    paired = {  # per round, job / direct of the same round: less sensitive to drifting load
        k: float(np.median(np.array(v) / np.array(times["direct"]))) for k, v in times.items()
    }
    iters = SETTINGS["max_iter"] + 1
    estimate = 1.0 + iters * per_iter / base
    lines = [
        "# Job overhead (goal: job / direct <= 1.05)",
        "",
        f"{platform.node()}, {os.cpu_count()} CPUs; best of {REPEATS}; settings {SETTINGS}",
        "",
        "| run | best wall [s] | best / best direct | median paired ratio | chi final |",
        "|---|---|---|---|---|",
        *(f"| {k} | {w:.2f} | {r:.3f} | {paired[k]:.3f} | {c:.6g} |" for k, w, r, c in rows),
        "",
        f"Store bookkeeping per iteration (history row + best motion + event, one transaction): "
        f"{per_iter * 1e3:.2f} ms; x {iters} iterations over the direct run: "
        f"ratio {estimate:.4f} from bookkeeping alone.",
    ]
    text = "\n".join(lines) + "\n"
    (results_dir / "bench_jobs.md").write_text(text)
    payload = {
        "times_s": times,
        "ratios_best": {k: r for k, _, r, _ in rows},
        "ratios_paired_median": paired,
        "bookkeeping_per_iteration_s": per_iter,
        "ratio_from_bookkeeping": estimate,
        "chi_final": chis,
    }
    (results_dir / "bench_jobs.json").write_text(json.dumps(payload, indent=2) + "\n")
    print(text)
